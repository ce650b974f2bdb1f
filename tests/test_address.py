"""Setting the course's GitHub address (tools/address.py) for the Colab and Binder links."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from tools import address

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(("given", "repo"), [("https://github.com/lab-a/imu-lab", "lab-a/imu-lab"),
                                             ("lab-a/imu-lab.git", "lab-a/imu-lab"),
                                             ("https://github.com/x1/y_z.v2/", "x1/y_z.v2")])
def test_an_address_is_read_in_its_usual_forms(given, repo):
    assert address.parse(given) == repo


@pytest.mark.parametrize("bad", ["imu-lab", "https://gitlab.com/a/b", "a/b/c", "", "-a/b"])
def test_a_wrong_address_is_refused_saying_how(bad):
    with pytest.raises(address.AddressError, match="https://github.com/OWNER/NAME"):
        address.parse(bad)


def test_the_address_lands_in_the_readme_and_every_notebook(tmp_path):
    (tmp_path / "notebooks").mkdir()
    for path in address.files(ROOT):
        shutil.copy(path, tmp_path / path.relative_to(ROOT))
    carrying = [p for p in address.files(tmp_path) if address.PLACEHOLDER in p.read_text(encoding="utf-8")]
    assert len(carrying) >= 11  # the README and every notebook
    changed = address.set_address("https://github.com/lab-a/imu-lab", tmp_path)
    assert sorted(changed) == sorted(carrying)
    readme = (tmp_path / "README.md").read_text(encoding="utf-8")
    assert "colab.research.google.com/github/lab-a/imu-lab/blob/main/notebooks/01_tilt_from_gravity.ipynb" in readme
    for path in (tmp_path / "notebooks").glob("*.ipynb"):
        nb = json.loads(path.read_text(encoding="utf-8"))  # still a notebook
        assert not any(address.PLACEHOLDER in "".join(c["source"]) for c in nb["cells"])
    assert address.set_address("other/repo", tmp_path) == []  # set once; nothing left to replace
    assert (ROOT / "README.md").read_text(encoding="utf-8").count(address.PLACEHOLDER) > 0  # the course untouched
