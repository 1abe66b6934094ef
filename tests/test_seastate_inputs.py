"""Sea-state inputs a hostile user gives: every bad one is refused in one line before any run
(scatter files with non-physical values, RAO tables asked for headings they do not hold, headings
and laws given twice, sea states and deck positions no ship meets), and the spacecraft bus mass is
bounded the same way."""

from __future__ import annotations

import math
from importlib import resources

import numpy as np
import pytest

from inertial_dr.bases.rao import load_rao
from inertial_dr.bases.waves import SeaState
from inertial_dr.cli import main
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.studies.seastate.scatter import load_scatter

SS = ["seastate", "--robot", "cart_puma", "--law", "jddag", "--hs", "1", "--tp", "8", "--record", "1.5", "--records", "1",
      "--ramp", "0.5", "--frequencies", "20", "--workers", "1", "--quiet"]


def _one_line(capsys, argv) -> str:
    """Run the command; it must refuse with rc 2 and one line; that line without its prefix."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("inertial-dr: error: "), err
    return err.strip().removeprefix("inertial-dr: error: ")


def _ss(tmp_path, *options: str) -> list[str]:
    """SS with ``options`` replacing its own of the same name."""
    argv, given = list(SS), [o for o in options if o.startswith("--")]
    for name in given:
        i = argv.index(name) if name in argv else None
        if i is not None:
            j = i + 1
            while j < len(argv) and not argv[j].startswith("--"):
                j += 1
            del argv[i:j]
    return argv + list(options) + ["--out", str(tmp_path / "sea")]


# ------------------------------------------------------------------ 17: scatter diagrams

SCATTER_HEADER = "hs_m,tz_s,occurrences\n"


@pytest.mark.parametrize("rows, message", [
    ("0.5,5.5,nan\n1.5,6.5,10\n", "row 1: occurrences must be a finite number >= 0, got nan"),
    ("0.5,5.5,10\n1.5,6.5,inf\n", "row 2: occurrences must be a finite number >= 0, got inf"),
    ("0.5,5.5,1e308\n1.5,6.5,1e308\n", "the occurrences add up to inf; scale them down (any unit will do)"),
    ("nan,5.5,10\n1.5,6.5,10\n", "row 1: hs_m must be a finite number > 0, got nan"),
    ("-0.5,5.5,10\n1.5,6.5,10\n", "row 1: hs_m must be a finite number > 0, got -0.5"),
    ("0.5,0,10\n1.5,6.5,10\n", "row 1: tz_s must be a finite number > 0, got 0"),
    ("0.5,-3,10\n1.5,6.5,10\n", "row 1: tz_s must be a finite number > 0, got -3"),
])
def test_a_scatter_file_with_values_no_sea_has_is_refused(tmp_path, rows, message):
    path = tmp_path / "s.csv"
    path.write_text(SCATTER_HEADER + rows)
    with pytest.raises(ConfigurationError) as info:
        load_scatter(path)
    assert str(info.value) == f"{path}: {message}"


GRID = "0.5,5.5,10\n0.5,6.5,20\n1.5,5.5,30\n1.5,6.5,40\n"


@pytest.mark.parametrize("text, message", [
    ("# total: 100\n" + SCATTER_HEADER + GRID.replace("40", "45"),
     "the occurrences add up to 105, not the 100 its '# total:' line says"),
    ("# total: lots\n" + SCATTER_HEADER + GRID, "its '# total:' line must be a number, got 'lots'"),
    (SCATTER_HEADER + GRID + "1.5,5.5,1\n", "row 5 gives the class hs_m 1.5, tz_s 5.5 again (row 3 gave it); "
                                              "give each class once"),
    (SCATTER_HEADER + GRID.replace("1.5,6.5,40\n", ""), "the classes are not a grid: no row for hs_m 1.5, tz_s 6.5 "
                                                        "(1 of the 2 x 2 classes missing); give every class, zeros "
                                                        "included"),
    (SCATTER_HEADER + GRID + "3.5,5.5,0\n3.5,6.5,0\n", "the classes are not a grid: hs_m centres must be equally "
                                                          "spaced; 1.5 to 3.5 m is not the 1 m of 0.5 to 1.5"),
    (SCATTER_HEADER + GRID.replace("0.5,", "0.25,"), "the lowest hs_m class (centre 0.25 m, 1.25 m wide) reaches "
                                                     "below 0"),
])
def test_a_scatter_file_that_does_not_add_up_or_is_not_a_grid_is_refused(tmp_path, text, message):
    path = tmp_path / "s.csv"
    path.write_text(text)
    with pytest.raises(ConfigurationError) as info:
        load_scatter(path)
    assert str(info.value) == f"{path}: {message}"


def test_a_users_grid_reads_as_its_shares(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text("# table: mine\n# total: 100\n" + SCATTER_HEADER + GRID)
    scatter = load_scatter(path)
    np.testing.assert_array_equal(scatter.probability, [[0.1, 0.2], [0.3, 0.4]])
    assert scatter.meta["table"] == "mine" and scatter.hs_width_m == 1.0
    assert scatter.hs_below(1.0) == pytest.approx(0.3, abs=1e-15)


def test_the_seastate_command_refuses_such_a_scatter_file_before_any_run(tmp_path, capsys):
    path = tmp_path / "s.csv"
    path.write_text(SCATTER_HEADER + "0.5,5.5,10\n1.5,6.5,nan\n")
    line = _one_line(capsys, _ss(tmp_path, "--scatter", str(path)))
    assert line == f"{path}: row 2: occurrences must be a finite number >= 0, got nan"
    assert not (tmp_path / "sea" / "operability.csv").exists()


# ------------------------------------------------------------------ 18: RAO headings


def _rao_csv(tmp_path, keep) -> str:
    """The bundled supply vessel's table with only the headings ``keep(heading_deg)`` selects."""
    text = resources.files("inertial_dr.data").joinpath("rao_supply.csv").read_text()
    lines = text.splitlines()
    header_end = next(i for i, line in enumerate(lines) if line.startswith("frequency_rad_s"))
    rows = [line for line in lines[header_end + 1:] if keep(float(line.split(",")[1]))]
    path = tmp_path / "rao.csv"
    path.write_text("\n".join(lines[: header_end + 1] + rows) + "\n")
    return str(path)


def test_a_table_of_following_seas_only_is_refused_in_head_seas(tmp_path, capsys):
    path = _rao_csv(tmp_path, lambda h: h == 0)
    table = load_rao(path)
    w = table.omega[:3]
    assert np.array_equal(table(w, np.zeros(3)), table.values[:3, 0])  # its own heading is served
    with pytest.raises(ConfigurationError, match="heading 180 deg is outside the RAO table's headings"):
        table(w, np.full(3, math.pi))
    line = _one_line(capsys, _ss(tmp_path, "--vessel", path, "--heading", "180"))
    assert line == (f"{path}: heading 180 deg is outside the RAO table's headings (0 deg, with their mirror "
                    "images 360 - heading about the centreline); give RAOs for it")


def test_a_half_table_is_completed_by_the_centreline_mirror(tmp_path):
    full = load_rao("supply")  # tabulated all round: its starboard half is the port half mirrored, to 1e-8
    half = load_rao(_rao_csv(tmp_path, lambda h: h <= 180))
    assert np.degrees(half.heading).max() == pytest.approx(350.0)  # 190..350 made by the mirror
    w = np.linspace(full.omega[0], full.omega[-1], 50)
    for heading_deg in (190.0, 245.0, 270.0, 333.0):
        b = np.full(w.size, math.radians(heading_deg))
        np.testing.assert_allclose(half(w, b), full(w, b), atol=1e-7)
    assert "mirror" in half.meta["headings"]


# ------------------------------------------------------------------ 19, 20: headings, percentages, laws


def test_headings_are_taken_modulo_360_and_one_given_twice_is_refused(tmp_path, capsys):
    line = _one_line(capsys, _ss(tmp_path, "--heading", "0", "360", "720"))
    assert line == "heading lists the same direction twice (modulo 360 deg): [0.0, 360.0, 720.0]; give each once"


def test_a_negative_heading_is_its_direction_in_0_to_360(tmp_path):
    from inertial_dr.sweep.seastate import grid_cells

    cells = grid_cells(["jddag"], [1.0], [8.0], [-90.0, 540.0])
    assert [c[1] for c in cells] == [270.0, 180.0]


def test_a_required_percentage_above_100_is_refused(tmp_path, capsys):
    assert _one_line(capsys, _ss(tmp_path, "--required-pct", "1000")) == "--required-pct must be <= 100, got 1000.0"


def test_a_law_given_twice_is_refused(tmp_path, capsys):
    assert _one_line(capsys, _ss(tmp_path, "--law", "jddag", "jddag")) == \
        "law lists jddag twice; give each law once"


def test_compare_refuses_a_law_given_twice_before_any_run(tmp_path, capsys, monkeypatch):
    import inertial_dr.studies.compare as compare

    monkeypatch.setattr(compare, "closed_loop_rows", lambda *a, **k: pytest.fail("a run started"))
    line = _one_line(capsys, ["compare", "--law", "jddag,dls,jddag", "--quick", "--out", str(tmp_path / "c")])
    assert line == "laws lists jddag twice; give each law once"


# ------------------------------------------------------------------ 10: compare's output


def test_compare_into_a_file_fails_before_any_run(tmp_path, capsys, monkeypatch):
    import inertial_dr.studies.compare as compare

    monkeypatch.setattr(compare, "compare", lambda *a, **k: pytest.fail("the comparison started"))
    f = tmp_path / "f"
    f.write_text("mine\n")
    assert _one_line(capsys, ["compare", "--quick", "--out", str(f)]) == f"Not a directory: {f / 'COMPARE.md'}"
    assert f.read_text() == "mine\n"


# ------------------------------------------------------------------ 21: sea states no ship meets


@pytest.mark.parametrize("options, message", [
    (["--hs", "1e6"], "hs_m must be <= 20 m (above the largest significant wave height measured, 19 m), got 1e+06"),
    (["--tp", "1e300"], "tp_s must be <= 30 s (beyond the longest ocean swell), got 1e+300"),
    (["--hs", "10", "--tp", "4"],
     "Hs 10 m with Tp 4 s is steeper than a sea can be: 2 pi Hs / (g Tp^2) = 0.4 > 0.0667, the limiting steepness "
     "of DNV-RP-C205 (2010) Sec. 3.5.5.4 at Tp 4 s"),
    (["--deck-position", "1e300", "0", "0"],
     "deck_position_m must lie within 250 m of the motion centre (half the longest ship, 458 m), got [1e+300, 0, 0]"),
])
def test_a_sea_state_or_deck_position_no_ship_meets_is_refused_before_any_run(tmp_path, capsys, options, message):
    assert _one_line(capsys, _ss(tmp_path, *options)) == message


def test_the_steepness_limit_falls_from_1_15_to_1_25_between_tp_8_and_15_s():
    g = 9.80665
    for tp, limit in ((6.0, 1 / 15), (8.0, 1 / 15), (11.5, (1 / 15 + 1 / 25) / 2), (15.0, 1 / 25), (20.0, 1 / 25)):
        hs_max = limit * g * tp**2 / (2 * math.pi)
        SeaState(hs_m=min(hs_max * 0.999, 20.0), tp_s=tp)
        if hs_max * 1.001 <= 20.0:
            with pytest.raises(ConfigurationError, match="steeper than a sea can be"):
                SeaState(hs_m=hs_max * 1.001, tp_s=tp)


# ------------------------------------------------------------------ 22: the spacecraft bus


def test_a_bus_heavier_than_any_spacecraft_is_refused(tmp_path, capsys):
    line = _one_line(capsys, ["space", "--bus-mass", "1e30", "--quick", "--quiet", "--out", str(tmp_path / "s")])
    assert line == ("bus_mass_kg must be <= 1e+06 kg (twice the ISS, the heaviest spacecraft; the arm's momentum "
                    "drowns in the rounding of a far heavier bus), got 1e+30")
