"""The linearised covariance and the intervals against independent oracles: numpy's normal
equations on a linear least-squares problem, an analytic Jacobian, scipy's t interval."""

import math

import numpy as np
import pytest
import scipy.stats

from inertial_dr.core.errors import ConfigurationError
from inertial_dr.studies.cirsse130 import least_squares as L
from inertial_dr.studies.cirsse130 import testbed as T
from inertial_dr.studies.cirsse130 import uncertainty as U


def _linear_problem(m=40, p=4, seed=3):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(m, p))
    y = A @ rng.normal(size=p) + 0.1 * rng.normal(size=m)
    beta, *_ = np.linalg.lstsq(A, y, rcond=None)
    return A, y, beta


def test_covariance_of_a_linear_fit_is_sigma2_inverse_normal_matrix():
    A, y, beta = _linear_problem()
    r = A @ beta - y
    cov, s2 = L.gauss_newton_covariance(A, r)
    sigma2 = np.sum(r**2) / (A.shape[0] - A.shape[1])
    assert s2 == pytest.approx(sigma2, rel=1e-12)
    np.testing.assert_allclose(cov, sigma2 * np.linalg.inv(A.T @ A), rtol=1e-10)


def test_covariance_through_the_finite_difference_jacobian_of_a_linear_model():
    A, y, beta = _linear_problem()
    _, J = L.central_jacobian(lambda pts: [A @ x - y for x in pts], beta, np.full(4, 0.3))
    np.testing.assert_allclose(J, A, rtol=1e-9, atol=1e-12)  # central differences are exact on a linear map


def test_central_jacobian_matches_the_analytic_one_on_a_toy_model():
    def f(x):
        return np.array([math.sin(x[0]) * x[1], math.exp(x[1]), x[0] ** 2 * x[1] ** 3])

    x = np.array([0.7, -0.4])
    value, J = L.central_jacobian(lambda pts: [f(p) for p in pts], x, np.array([1e-5, 1e-5]))
    analytic = np.array([[math.cos(x[0]) * x[1], math.sin(x[0])],
                         [0.0, math.exp(x[1])],
                         [2 * x[0] * x[1] ** 3, 3 * x[0] ** 2 * x[1] ** 2]])
    np.testing.assert_allclose(value, f(x))
    np.testing.assert_allclose(J, analytic, rtol=1e-8, atol=1e-10)


def test_interval_is_scipys_t_interval_on_its_scale():
    lo, hi = L.prediction_interval(3.0, "linear", 0.25, 0.9, dof=13)
    assert (lo, hi) == pytest.approx(scipy.stats.t.interval(0.9, 13, loc=3.0, scale=0.5), rel=1e-12)
    lo, hi = L.prediction_interval(3.0, "log", 0.25, 0.9, dof=13)
    ref = scipy.stats.t.interval(0.9, 13, loc=math.log(3.0), scale=0.5)
    assert (math.log(lo), math.log(hi)) == pytest.approx(ref, rel=1e-12)


@pytest.mark.parametrize("J, r, match", [
    (np.ones((3, 3)), np.ones(3), "3 residuals cannot"),
    (np.column_stack([np.arange(5.0), 2 * np.arange(5.0)]), np.ones(5), "rank below 2"),
    (np.array([[1.0], [math.nan], [0.0]]), np.ones(3), "non-finite"),
    (np.ones((4, 2)), np.ones(3), "Jacobian of shape"),
])
def test_bad_covariance_input_is_a_one_line_error(J, r, match):
    with pytest.raises(ConfigurationError, match=match):
        L.gauss_newton_covariance(J, r)


def test_bad_steps_and_bounds_are_one_line_errors():
    with pytest.raises(ConfigurationError, match="positive and finite"):
        L.central_jacobian(lambda pts: pts, np.zeros(2), np.array([1e-3, 0.0]))
    low = T.PARAMETERS["friction_scale"].low
    with pytest.raises(ConfigurationError, match="at a bound"):
        U.steps_of(["friction_scale"], {"friction_scale": low})
    with pytest.raises(ConfigurationError, match="variance"):
        L.prediction_interval(1.0, "log", -1.0)
    with pytest.raises(ConfigurationError, match="not held-out cases"):
        U.intervals(cases=("step_10deg",))
    with pytest.raises(ConfigurationError, match="two or more distinct seeds"):
        U.seed_spread(T.testbed_config(), seeds=(130,))


def test_steps_shrink_to_stay_inside_the_range():
    p = T.PARAMETERS["friction_scale"]
    h = U.steps_of(["friction_scale"], {"friction_scale": p.low + 0.001})
    assert h[0] == pytest.approx(0.001) and h[0] < U.STEP_FRACTION * (p.high - p.low)


def test_covariance_with_a_prior_is_the_posteriors_by_numpy():
    A, y, beta = _linear_problem()
    r = A @ beta - y
    v = np.array([0.5, 2.0, 0.01, 1.0])
    cov, s2 = L.gauss_newton_covariance(A, r, v)
    np.testing.assert_allclose(cov, np.linalg.inv(A.T @ A / s2 + np.diag(1 / v)), rtol=1e-10)
    flat, _ = L.gauss_newton_covariance(A, r, np.full(4, math.inf))  # no prior: the fit's own
    np.testing.assert_allclose(flat, s2 * np.linalg.inv(A.T @ A), rtol=1e-10)
    with pytest.raises(ConfigurationError, match="prior variances"):
        L.gauss_newton_covariance(A, r, np.array([1.0, -1.0, 1.0, 1.0]))


def test_the_command_refuses_a_training_case_in_one_line(tmp_path, capsys):
    assert U.main(["--out", str(tmp_path), "--cases", "step_10deg"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not held-out cases: ['step_10deg']" in err
    assert not (tmp_path / "intervals.json").exists()


def test_reused_centre_rows_give_the_same_intervals_without_running_the_centre_or_its_seed(monkeypatch):
    from inertial_dr.studies.cirsse130 import calibrate as C

    config = T.testbed_config()
    kw = dict(names=("latency_s",), cases=("random_normal_0.25deg",), seeds=(130, 131), duration_s=1.0)
    plain = U.intervals(config, **kw)
    center = C.case_rows(config, tuple(C.TRAINING_CASES) + kw["cases"], duration_s=1.0)
    points, runs = [], []
    population_rows, run_cases = C.population_rows, T.run_cases
    monkeypatch.setattr(C, "population_rows", lambda configs, *a, **k: points.extend(configs) or population_rows(configs, *a, **k))
    monkeypatch.setattr(T, "run_cases", lambda r, **k: runs.extend(r) or run_cases(r, **k))
    reused = U.intervals(config, center_rows=center, **kw)
    assert len(points) == 2 and config not in points  # the two stepped points only
    assert {case.disturbance.seed for case, *_ in runs} == {131}  # seed 130 is the centre rows'
    np.testing.assert_array_equal(reused["values"], plain["values"])
    np.testing.assert_array_equal(reused["jacobian"], plain["jacobian"])
    assert [r["variance"] for r in reused["rows"]] == [r["variance"] for r in plain["rows"]]
    with pytest.raises(ConfigurationError, match="the centre rows lack"):
        U.intervals(config, center_rows=[r for r in center if r["case"] != "random_normal_0.25deg"], **kw)


def test_a_known_value_skips_the_centre_of_the_central_jacobian():
    A = np.array([[1.0, 2.0], [3.0, -1.0]])
    seen = []
    value, J = L.central_jacobian(lambda pts: seen.extend(pts) or [A @ p for p in pts], np.ones(2), np.full(2, 0.1),
                                  value=np.array([7.0, 7.0]))
    assert len(seen) == 4 and value.tolist() == [7.0, 7.0]
    np.testing.assert_allclose(J, A, rtol=1e-12)


def test_groups_split_the_held_out_rows_by_case_kind_and_a_mse():
    assert U.group_of({"case": "step_20deg", "quantity": "max_overshoot"}) == "steps"
    assert U.group_of({"case": "sine_10deg_8s", "quantity": "mse"}) == "sines"
    assert U.group_of({"case": "sine_10deg_4s", "quantity": "a_mse"}) == "sine A_MSE"
    assert U.group_of({"case": "random_uniform_0.5deg", "quantity": "mse"}) == "random magnitudes"
    assert U.group_of({"case": "random_normal_0.25deg", "quantity": "a_mse"}) == "random A_MSE"
