"""Old spellings whose meaning moved are refused with the new one, never misread: --payload names
the link a load rides on, --load gives the load itself."""

from __future__ import annotations

import pytest
from conftest import run_cli

OLD_SPELLINGS = [
    (("eval", "t.h5", "--q", "0,0,0", "--payload", "2,0,0,0.05"),
     "--payload names the link a load rides on; give the load itself as --load 2,0,0,0.05"),
    (("eval", "t.h5", "--q", "0,0,0", "--payload", "tool0"), "eval takes no link"),
    (("simulate", "rod3", "--payload", "1"), "give the load itself as --load 1"),
    (("simulate", "rod3", "--payload", "3", "--payload-known"), "give the load itself as --load 3"),
    (("simulate", "rod3", "--load", "3", "--payload-known"), "--payload-known is now --load-known"),
    (("simulate", "rod3", "--payload", "tool0"), "give the load's mass as --load MASS"),
    (("simulate", "rod3", "--load", "2,0,0,0.05"), "give the load's mass alone"),
    (("excite", "ur5", "--simulate", "--payload", "2,0,0,0.05", "--payload-frame", "tool0", "-o", "x.csv"),
     "give the load itself as --load 2,0,0,0.05"),
    (("excite", "ur5", "--simulate", "--load", "2,0,0,0.05", "--payload-frame", "tool0", "-o", "x.csv"),
     "--payload-frame is now --payload: give --payload tool0 --load MASS,CX,CY,CZ"),
    (("build", "rod3", "--payload", "2", "-o", "x.h"), "--payload names the link a load rides on (a link"),
    (("fit", "rod3", "--data", "log.csv", "--payload", "1,0,0,0", "-o", "x.h5"), "not the load's values"),
]


@pytest.mark.parametrize(("args", "message"), OLD_SPELLINGS, ids=[" ".join(a) for a, _ in OLD_SPELLINGS])
def test_an_old_spelling_is_a_usage_error_saying_the_new_one(fresh_dir, args, message):
    done = run_cli(*args)
    errors = [line for line in done.output.splitlines() if line.startswith("Error:")]
    assert done.exit_code == 2 and len(errors) == 1 and message in errors[0], done.output
    assert "Traceback" not in done.output and not any(fresh_dir.iterdir())


def test_the_new_spellings_parse(fresh_dir):
    """--payload LINK and --load MASS,... reach excite's simulated log (a load on rod3's link3)."""
    done = run_cli("excite", "rod3", "--simulate", "--seconds", "0.1", "--payload", "link3", "--load",
                   "0.5,0,0,0.1", "-o", "log.csv", ok=True)
    assert done.exit_code == 0 and (fresh_dir / "log.csv").read_text().count("\n") > 10
    assert run_cli("excite", "rod3", "--payload", "link3", "-o", "x.csv").exit_code == 1  # --payload places --load
