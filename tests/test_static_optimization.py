"""Static optimization (Eq. 19): KKT, agreement with SLSQP, the Eq. 18 form, infeasible frames, other criteria."""

import numpy as np
import pytest
from conftest import gentle_state
from scipy.optimize import minimize

import jumper
from jumper.dynamics.static_optimization import kkt_residuals, solve_cubic, static_optimization

AREAS_MM2 = np.array([4200, 9500, 9200, 6600, 18500, 800, 4000, 6600, 9000])  # Table 2


def random_problems(n, seed):
    """Feasible problems built from known interior stresses and realistic moment arms [MPa units]."""
    rng = np.random.default_rng(seed)
    arms = rng.normal(scale=0.04, size=(n, 3, 9))
    H = arms * AREAS_MM2  # N m per MPa
    sigma = rng.uniform(0.01, 0.6, size=(n, 9))
    return H, np.einsum("nkm,nm->nk", H, sigma)


def slsqp(H, b, objective="cubic", lo=0.01, hi=0.6):
    f = {"cubic": (lambda s: np.sum(s**3), lambda s: 3 * s**2),
         "squared": (lambda s: np.sum(s**2), lambda s: 2 * s)}[objective]
    res = minimize(f[0], np.full(9, 0.3), jac=f[1], method="SLSQP", bounds=[(lo, hi)] * 9,
                   constraints=[{"type": "eq", "fun": lambda s: H @ s - b, "jac": lambda s: H}],
                   options={"ftol": 1e-13, "maxiter": 1000})
    # mode 8 ("Positive directional derivative for linesearch") is SLSQP stalling at its optimum within round-off
    # (ftol 1e-13); accepted only when the equality constraints then hold to 1e-9 of the torques
    stalled = res.status == 8 and np.abs(H @ res.x - b).max() < 1e-9 * (1 + np.abs(b).max())
    assert res.success or stalled, res.message
    return res.x


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_kkt_on_random_feasible_problems(seed):
    H, b = random_problems(300, seed)
    r = solve_cubic(H, b, 0.01, 0.6)
    assert np.all(r.status == "ok")
    primal, dual = kkt_residuals(H, b, r.sigma / 1e6, r.mu, 0.01, 0.6)
    assert np.all(primal <= 1e-8 * (1 + np.abs(b).max(axis=1)))  # torque balance [N m]
    assert np.all(dual <= 1e-8)  # stationarity and multiplier signs [MPa^2]
    assert np.all((r.sigma >= 0.01e6 - 1e-6) & (r.sigma <= 0.6e6 + 1e-6))


@pytest.mark.parametrize("seed", [3, 4])
def test_agrees_with_slsqp(seed):
    H, b = random_problems(15, seed)
    r = solve_cubic(H, b, 0.01, 0.6)
    for k in range(15):
        assert np.abs(r.sigma[k] / 1e6 - slsqp(H[k], b[k])).max() < 1e-6  # MPa


def test_eq18_form_has_the_same_solution(model):
    """G tau'' = H sigma (Eq. 18, with the paper's G and H) solved by SLSQP gives our solution."""
    from jumper.dynamics.paper_matrices import B_tau_matrix, D_matrix, mass_matrix
    from jumper.model.kinematics import joint_and_com_positions, segment_angles

    q, v, a, p, _, p_ddot = gentle_state(model, 3, 8)
    sol = jumper.inverse_dynamics(model, p, p_ddot, "right")
    assert np.all(sol.status == "ok"), sol.status
    from jumper.dynamics.muscle_paths import leg_muscle_geometry

    theta = segment_angles(model, q)
    O, C = joint_and_com_positions(model, q[:, :2], theta)
    geo = leg_muscle_geometry(model, O, theta, "right")
    B_sigma = geo.B_sigma(model, C, model.muscles.areas)
    for k in range(3):
        D = D_matrix(model, p[k])
        Mbar_inv = np.linalg.inv(D.T @ mass_matrix(model) @ D)
        Btt = B_tau_matrix(model)[:, [7, 8, 9]]
        G = Btt.T @ D @ Mbar_inv @ D.T @ Btt
        Hp = Btt.T @ D @ Mbar_inv @ D.T @ B_sigma[k] * 1e6  # per MPa
        rhs = G @ sol.joint_torques[k, [7, 8, 9]]
        x = slsqp(Hp, rhs)
        assert np.abs(x - sol.muscle_stresses[k] / 1e6).max() < 1e-6
        # and the identity behind it: H = G R A
        assert np.allclose(Hp, G @ (sol.moment_arms[k] * model.muscles.areas * 1e6), rtol=1e-9, atol=1e-9)


def test_infeasible_frames_are_flagged_not_clipped():
    H, b = random_problems(6, 9)
    b[[1, 4]] *= 50.0  # beyond what the muscles can give at 0.6 MPa
    r = solve_cubic(H, b, 0.01, 0.6)
    assert list(r.status) == ["ok", "infeasible", "ok", "ok", "infeasible", "ok"]
    assert np.isnan(r.sigma[[1, 4]]).all() and np.isfinite(r.sigma[[0, 2, 3, 5]]).all()


def test_reserve_torques_make_infeasible_frames_solvable_and_are_reported():
    H, b = random_problems(4, 10)
    b[2] *= 50.0
    r = solve_cubic(H, b, 0.01, 0.6, reserve_weight=1e3)
    assert np.all(r.status == "ok")
    made = np.einsum("nkm,nm->nk", H, r.sigma / 1e6) + r.reserve
    assert np.abs(made - b).max() < 1e-6 * np.abs(b).max()
    assert np.abs(r.reserve[2]).max() > 10.0  # N m: the reserve does real work on the infeasible frame
    assert np.abs(r.reserve[[0, 1, 3]]).max() < 1.0  # and little where the muscles suffice


def test_squared_criterion_matches_slsqp():
    H, b = random_problems(8, 11)
    r = static_optimization(H / AREAS_MM2 * 1e-6 * 1e6, b, AREAS_MM2 * 1e-6, 0.01e6, 0.6e6, "squared")
    assert np.all(r.status == "ok")
    for k in range(8):
        assert np.abs(r.sigma[k] / 1e6 - slsqp(H[k], b[k], "squared")).max() < 1e-6


def test_minmax_criterion_finds_the_smallest_peak():
    from scipy.optimize import linprog

    H, b = random_problems(5, 12)
    r = static_optimization(H / AREAS_MM2, b, AREAS_MM2 * 1e-6, 0.01e6, 0.6e6, "minmax")
    for k in range(5):
        c = np.r_[np.zeros(9), 1.0]
        lp = linprog(c, A_ub=np.hstack((np.eye(9), -np.ones((9, 1)))), b_ub=np.zeros(9),
                     A_eq=np.hstack((H[k], np.zeros((3, 1)))), b_eq=b[k], bounds=[(0.01, 0.6)] * 10)
        assert r.sigma[k].max() / 1e6 == pytest.approx(lp.x[-1], abs=1e-7)
        assert np.abs(H[k] @ (r.sigma[k] / 1e6) - b[k]).max() < 1e-6


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"criterion": "quartic"}, "criterion must be one of"),  # unknown criterion
        ({"criterion": "squared", "reserve_weight": 1.0}, "reserve torques need criterion 'cubic'"),
        ({"reserve_weight": -1.0}, "positive reserve_weight"),  # a negative penalty makes no sense
    ],
)
def test_bad_options(kwargs, message):
    H, b = random_problems(2, 13)
    with pytest.raises(jumper.JumperError, match=message):
        static_optimization(H / AREAS_MM2, b, AREAS_MM2 * 1e-6, 0.01e6, 0.6e6, **kwargs)


def test_pipeline_torques_are_reproduced_by_the_muscles(model):
    _, _, _, p, _, p_ddot = gentle_state(model, 20, 14)
    support = ["right"] * 10 + ["left"] * 10
    sol = jumper.inverse_dynamics(model, p, p_ddot, support, reserve_weight=None)
    ok = sol.status == "ok"
    assert ok.sum() >= 1
    assert np.nanmax(sol.torque_balance_error()[ok]) < 1e-7
    assert np.all(np.isnan(sol.muscle_forces[~ok])) and np.all(np.isin(sol.status[~ok], ["infeasible"]))


@pytest.fixture(scope="module")
def smooth_series(model):
    """H (N, 3, 9) [N m/MPa], b (N, 3) [N m] of a SYNTHETIC slow single-support motion, 600 frames at 200 Hz."""
    from jumper.dynamics.muscle_paths import leg_muscle_geometry
    from jumper.export.peers import smooth_single_support
    from jumper.model.kinematics import p_from_q, rigid_velocity_acceleration
    from jumper.model.names import LEG_JOINTS

    t, q, v, a = smooth_single_support(model, duration=3.0, rate=200.0, seed=2)
    p = p_from_q(model, q)
    _, p_ddot = rigid_velocity_acceleration(model, q, v, a)
    sol = jumper.inverse_dynamics(model, p, p_ddot, "right", muscles=False)
    O, theta = sol.configuration()
    geo = leg_muscle_geometry(model, O, theta, "right", "always")
    return geo.moment_arms * (model.muscles.areas * 1e6), sol.joint_torques[:, list(LEG_JOINTS["right"])]


@pytest.mark.parametrize(
    "order",
    [
        "time",  # warm starts from neighbours in time: most frames start next to their optimum
        "shuffled",  # unrelated neighbours: most frames fail the 20 % torque test, so all start cold
    ],
)
def test_warm_started_series_equals_cold_starts(model, smooth_series, order):
    from jumper.dynamics.static_optimization import solve_cubic_series

    H, b = smooth_series
    if order == "shuffled":
        perm = np.random.default_rng(5).permutation(len(b))
        H, b = H[perm], b[perm]
    ms = model.muscles
    lo, hi = ms.stress_min / 1e6, ms.stress_max / 1e6
    cold = solve_cubic(H, b, lo, hi)
    warm = solve_cubic_series(H, b, lo, hi, min_frames=32)  # 600 frames: below the default WARM_MIN, so lowered
    assert list(warm.status) == list(cold.status)
    ok = cold.status == "ok"
    assert ok.sum() > 500  # the slow motion is mostly within the muscles' capacity
    # both meet the KKT conditions to the solver's tolerance; the stresses then agree to 1e-9 MPa (cubic cost:
    # strictly convex on the free stresses, so the optimum is unique)
    assert np.abs(warm.sigma[ok] - cold.sigma[ok]).max() < 1e-3  # [Pa]
    assert warm.primal_residual[ok].max() < 1e-8 and warm.dual_residual[ok].max() < 1e-9
    if order == "time":
        # the point of it: frames next to a solved neighbour converge in fewer Newton iterations
        assert np.median(warm.iterations[ok]) < np.median(cold.iterations[ok])


def test_short_series_are_solved_cold_in_one_call(model, smooth_series, monkeypatch):
    """Below WARM_MIN frames the series is one cold call (cheaper there); at or above it, the warm levels run."""
    import jumper.dynamics.static_optimization as so

    H, b = smooth_series
    ms = model.muscles
    lo, hi = ms.stress_min / 1e6, ms.stress_max / 1e6
    calls = []
    real = so.solve_cubic
    monkeypatch.setattr(so, "solve_cubic", lambda H, b, *a, **k: calls.append(len(b)) or real(H, b, *a, **k))
    so.solve_cubic_series(H, b, lo, hi)
    assert calls == [len(b)]  # 600 < WARM_MIN: one cold call on every frame
    calls.clear()
    so.solve_cubic_series(H, b, lo, hi, min_frames=len(b))
    assert calls == [len(b) // 8 + (len(b) % 8 > 0), len(b) - (len(b) // 8 + (len(b) % 8 > 0))]  # coarse, then rest


@pytest.mark.parametrize(
    ("k", "weighted"),
    [
        (3, False),  # the legs' case: 3 torques, H H^T (the least-norm start)
        (3, True),  # H diag(w) H^T, the Newton step's curvature; determinant by the cofactor formula
        (2, True),  # any other size: the same pairs, determinant by LAPACK
    ],
)
def test_batched_gram_and_determinant_match_numpy(k, weighted):
    """The hand-written batched products equal numpy's stacked matmul and linalg.det to round-off."""
    from jumper.dynamics.static_optimization import _det, _gram, _matvec, _rmatvec

    rng = np.random.default_rng(7)
    H = rng.normal(size=(50, k, 9))
    w = rng.uniform(0.5, 2.0, size=(50, 9)) if weighted else None
    G = _gram(H, w)
    expected = (H * (1.0 if w is None else w[:, None, :])) @ np.swapaxes(H, 1, 2)
    assert np.abs(G - expected).max() < 1e-12 * np.abs(expected).max()
    assert np.allclose(_det(G), np.linalg.det(expected), rtol=1e-11, atol=0.0)
    x, y = rng.normal(size=(50, 9)), rng.normal(size=(50, k))
    assert np.allclose(_matvec(H, x), (H @ x[..., None])[..., 0], rtol=1e-13, atol=1e-13)
    assert np.allclose(_rmatvec(H, y), (y[:, None, :] @ H)[:, 0, :], rtol=1e-13, atol=1e-13)
