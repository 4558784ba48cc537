"""The committed motion's contacts take off with the solver's angular momentum (jumper.synthesis.pieces)."""

import numpy as np
import pinocchio as pin
import pytest

from jumper.model.kinematics import angular_momentum
from jumper.synthesis.committed_files import read_nodes
from jumper.synthesis.curves import bump
from jumper.synthesis.pieces import Builder


def test_the_share_bump_keeps_the_flat_sub_phase_ends():
    # 64 u^3 (1 - u)^3: 1 at u = 1/2; value, rate and acceleration zero at both ends (central differences, h = 1e-4
    # of the span: the rate there is O(h^2) = 1e-8 times the bump's scale, the acceleration O(h) = 1e-4)
    t0, t1, h = 0.2, 0.26, 0.06e-4
    assert bump(np.array([0.23]), t0, t1)[0] == pytest.approx(1.0, abs=1e-15)
    for end in (t0, t1):
        inside = end + h if end == t0 else end - h
        y = bump(np.array([end, inside, inside + (h if end == t0 else -h)]), t0, t1)
        assert y[0] == 0.0 and abs(y[1]) <= 64 * (h / (t1 - t0)) ** 3 * 1.01
    assert bump(np.array([0.1, 0.3]), t0, t1).tolist() == [0.0, 0.0]  # nothing outside the flat sub-phase


@pytest.fixture(scope="module")
def nodes(model):
    return read_nodes(model)[0]


@pytest.mark.parametrize(
    ("match", "agrees"),
    [
        (True, True),  # the flat sub-phase's share bump gives the take-off node's angular momentum exactly
        (False, False),  # without it the built contact takes off with another (0.15 kg m^2/s off for the hop)
    ],
)
def test_the_hop_takes_off_with_the_solvers_angular_momentum(model, nodes, match, agrees):
    subs = nodes.subphases
    first, last = subs[1][3], subs[3][4]
    pm = model.pin_model
    M = pin.crba(pm, pm.createData(), nodes.q[first])
    M = np.triu(M) + np.triu(M, 1).T
    b = Builder(model, nodes, match_take_off=match)
    v_td, a_td = b.still_landing(1, nodes.q[first], M[:3] @ nodes.v[first])
    q_to, v_to, _ = b.contact(1, 0.0, (nodes.q[first].copy(), v_td, a_td))
    built = float(angular_momentum(model, q_to[None], v_to[None])[0])  # from the take-off state itself
    solver = float(angular_momentum(model, nodes.q[last][None], nodes.v[last][None])[0])
    # exact up to the Picard iteration's 1e-12 rad on the trunk angle and the grid's cubic quadrature of L_dot
    assert (abs(built - solver) <= 1e-6 * abs(solver)) is agrees, (built, solver)
    if match:
        share = b.corrections["take_off_match"]["TO1"]["share_bump"]
        assert 0.0 < abs(share) < 0.2  # a small shift of the pressure centre between heel and toe


@pytest.mark.parametrize(
    ("record", "expected"),
    [
        ({}, (False, False)),  # a record written before the options existed (the bundled jump of 2026-12-15)
        ({"construction": {"match_take_off": True}}, (True, False)),  # session 12's record: no range keeping yet
        ({"construction": {"match_take_off": False, "keep_ranges": True}}, (False, True)),
        ({"construction": {"match_take_off": True, "keep_ranges": True}}, (True, True)),
    ],
)
def test_a_rebuild_uses_the_records_construction(record, expected):
    from jumper.synthesis.committed_files import construction

    assert construction(record) == dict(zip(("match_take_off", "keep_ranges"), expected, strict=True))


@pytest.mark.parametrize(
    "options",
    [
        {"match_take_off": True, "keep_ranges": True},  # the bundled jump's (2026-12-25, session 13)
        {"match_take_off": False, "keep_ranges": False},
        None,  # not given: the defaults
    ],
)
def test_the_nodes_file_carries_the_construction_a_rebuild_uses(model, tmp_path, options):
    # rebuild() and the rebuild test read the options from ocp_nodes.json's record: before session 13 it had none,
    # so a motion built with the match was rebuilt without it
    import json

    from jumper.synthesis.committed_files import construction, data_dir, read_nodes, write_nodes

    solution = json.loads((data_dir() / "ocp_nodes.json").read_text(encoding="utf-8"))["solution"]
    write_nodes(solution, model, "test", tmp_path, options)
    _, record = read_nodes(model, tmp_path / "ocp_nodes.json")
    expected = {"match_take_off": False, "keep_ranges": False} if options is None else options
    assert construction(record) == record["construction"] == expected
