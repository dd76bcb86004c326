"""tests/vectors/ is what the current compiler makes, and each vector's
three files agree with each other (the C tests rely on both)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from plancc.plan.describe import show_json
from plancc.formats.planfile import decode_plan, plan_id
from plancc.plan.trajectory import sample

ROOT = Path(__file__).resolve().parents[2]
VEC = ROOT / "tests/vectors"
NAMES = sorted(p.stem for p in VEC.glob("*.bin"))


def test_there_are_vectors_for_three_parts():
    parts = {n.split("-")[0] for n in NAMES}
    assert len(parts) >= 3, NAMES


def test_vectors_are_up_to_date():
    r = subprocess.run([sys.executable, str(ROOT / "tools/make_vectors.py"), "--check"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("name", NAMES)
def test_vector_files_agree(name):
    data = (VEC / f"{name}.bin").read_bytes()
    plan = decode_plan(data, name)
    assert json.loads((VEC / f"{name}.json").read_text()) == json.loads(json.dumps(show_json(plan, plan_id(data))))
    rows = np.loadtxt(VEC / f"{name}.csv", delimiter=",", skiprows=1)
    assert (VEC / f"{name}.csv").read_text().splitlines()[0] == "t,phi,beta,psi_left,psi_right"
    ref = sample(plan, 50.0)
    assert rows.shape == ref.shape
    assert np.allclose(rows, ref, rtol=1e-8, atol=1e-8)
