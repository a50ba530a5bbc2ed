"""§V-F's campaign with ideal perception, without ViSP: the same pose set as the crate's
tests/loop_without_visp.rs (4 poses, seed 1), and what that test asserts."""

from pathlib import Path

import numpy as np
import pytest

import constrained_servo as cs

EXPERIMENT = Path(__file__).resolve().parents[2] / "data" / "scenarios" / "experiment_default.toml"


def test_case1_converges_on_every_pair_with_every_node_in_the_image():
    rows = cs.campaign(EXPERIMENT, laws="case1", poses=4, seed=1)
    assert len(rows["law"]) == 12  # 4 × 3 ordered pairs
    assert all(isinstance(v, np.ndarray) and v.shape == (12,) for v in rows.values())
    assert set(rows["law"]) == {"case1"} and set(rows["plant"]) == {"free_flying"}
    assert rows["converged"].dtype == bool and rows["converged"].all()
    assert set(rows["stop_reason"]) == {"converged"}
    assert (rows["violations_eye_in_hand"] == 0).all()
    assert (rows["eye_in_hand_min_margin_px"] > 0).all()
    assert ((rows["iterations"] >= 100) & (rows["iterations"] < 400)).all()
    assert (rows["i"] != rows["j"]).all()
    assert (rows["final_translation_error_m"] < 1e-2).all()
    assert set(rows["detail"]) == {""}
    # The same seed, the same rows.
    again = cs.campaign(EXPERIMENT, laws="case1", poses=4, seed=1)
    np.testing.assert_array_equal(again["iterations"], rows["iterations"])
    np.testing.assert_array_equal(again["eye_in_hand_min_margin_px"], rows["eye_in_hand_min_margin_px"])


def test_a_gantry_law_fails_naming_the_missing_feature_and_errors_are_the_crates():
    rows = cs.campaign(EXPERIMENT, laws="case0,case3", poses=2, seed=1)
    assert list(rows["law"]) == ["case0", "case0", "case3", "case3"]
    assert list(rows["stop_reason"][2:]) == ["failed", "failed"]
    assert all("needs the `visp` feature" in d for d in rows["detail"][2:])
    with pytest.raises(ValueError, match=r"^laws: `case9`: expected all or one of case0, case1"):
        cs.campaign(EXPERIMENT, laws="case9")
    with pytest.raises(OSError, match=r"^cannot read experiment .*missing\.toml"):
        cs.campaign(EXPERIMENT.with_name("missing.toml"))
    with pytest.raises(ValueError, match=r"^1 poses asked, outside the allowed range 2\.\.=1000$"):
        cs.campaign(EXPERIMENT, poses=1)
