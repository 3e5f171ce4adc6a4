"""fvdem_studies: the seed's studies, one package each, on fvdem's public API.

Outside the library: nothing in fvdem imports them (docs/architecture.md).
"""

from pathlib import Path


def checkout_root() -> Path:
    """The source checkout whose ``cases/`` and ``docs/`` the studies read and write: the
    one this package lies in (an editable install), else the current directory when it is
    one (``pip install .`` and run from the checkout, as CI does), else the former."""
    here = Path(__file__).resolve().parents[2]
    for root in (here, Path.cwd()):
        if (root / "cases").is_dir() and (root / "docs").is_dir():
            return root
    return here
