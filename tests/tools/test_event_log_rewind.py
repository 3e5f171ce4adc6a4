"""A blow-up rewind of the reinsertion log (fvdem.run.activities.writers.EventLog): the
log is opened with ties allowed (several grains of one event share its time), and its
rewind must allow them too (a 4 mm dispersion run failed its rewind on two grains
reinserted in one step)."""

import types

import numpy as np

from fvdem.run.activities.writers import ReinsertionLog


def test_rewind_keeps_the_grains_of_one_event_and_drops_the_later_rows(tmp_path):
    path = tmp_path / "reinsertions.csv"
    sim = types.SimpleNamespace(fresh=True, output_time=0.0,
                                particles=types.SimpleNamespace(id=np.arange(5)),
                                reinserter=types.SimpleNamespace(listeners=[]))
    log = ReinsertionLog(path)
    log.start(sim)
    for t, idx in ((0.1, [0, 1]), (0.2, [2, 3]), (0.3, [4])):  # ties within an event
        sim.output_time = t
        old = np.full((len(idx), 2), 1.0)
        log._event(t, np.array(idx), old, old * 0.0)
    log.rewind(sim, 0.25)
    log.finish(sim)
    text = path.read_text().splitlines()
    assert len(text) == 1 + 4                       # header + the two events up to 0.25 s
    assert [float(r.split(",")[0]) for r in text[1:]] == [0.1, 0.1, 0.2, 0.2]
