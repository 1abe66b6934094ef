"""SimResult into python-control: ``to_time_response`` gives a ``TimeResponseData`` whose arrays
are the run's own, labelled by the run's coordinates, and control's own tools work on it."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

control = pytest.importorskip("control")

import inertial_dr as idr
from inertial_dr.core.errors import ConfigurationError


@pytest.fixture(scope="module")
def run():
    return idr.simulate(idr.Scenario(duration_s=0.1, disturbance=idr.Step("pan", 0.02, 0.01), name="short_step"))


def test_the_time_response_holds_the_runs_arrays(run):
    response = run.to_time_response()
    assert isinstance(response, control.TimeResponseData)
    np.testing.assert_array_equal(response.time, run.t)
    np.testing.assert_array_equal(response.outputs, run.error.T)  # one row per output
    np.testing.assert_array_equal(response.inputs, run.tau.T)
    np.testing.assert_array_equal(response.states, np.vstack([run.q.T, run.v.T]))
    assert response.output_labels == ["error_x_m", "error_y_m", "error_z_m", "error_phi_rad"]
    names = run.meta["v_names"]
    assert response.input_labels == [f"tau_{n}" for n in names]
    assert response.state_labels[-1] == f"v_{names[-1]}" and response.sysname == "short_step"


def test_the_outputs_may_be_the_configuration(run):
    response = run.to_time_response(outputs="q")
    np.testing.assert_array_equal(response.outputs, run.q.T)
    assert response.output_labels == [f"q_{n}" for n in run.meta["q_names"]]


def test_controls_own_tools_work_on_it(run):
    response = run.to_time_response()
    frame = response.to_pandas()  # control's own export: time, inputs, outputs, states by label
    np.testing.assert_array_equal(frame["time"], run.t)
    np.testing.assert_array_equal(frame["error_phi_rad"], run.error[:, 3])
    np.testing.assert_array_equal(frame[f"tau_{run.meta['v_names'][0]}"], run.tau[:, 0])
    plot = response.plot(plot_inputs=False)  # control's time-response plot, one axis per output
    assert plot.lines.shape[0] == 4
    np.testing.assert_array_equal(plot.lines[1, 0][0].get_ydata(), run.error[:, 1])


def test_an_unknown_output_is_one_clear_error(run):
    with pytest.raises(ConfigurationError, match='outputs must be "error" or "q", got \'tau\''):
        run.to_time_response(outputs="tau")
