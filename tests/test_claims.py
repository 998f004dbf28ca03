import pytest

from commaware import claims
from commaware.claims import Claim, REGISTRY, check_rule, evaluate, write_stage


def test_registry_ids_are_unique_and_prefixed():
    assert REGISTRY, "registry is empty"
    for cid, claim in REGISTRY.items():
        assert cid == claim.id
        assert cid.split(".")[0] in {"ch2", "ch3", "ch4", "ch5", "ch6"}


def test_foundation_claim_ids_present():
    for cid in ("ch2.fit_recovers_n_pl", "ch2.fit_recovers_shadowing", "ch2.prob_predictor_calibrated",
                "ch2.shadowing_predictor_beats_path_loss", "ch2.lemma3_convex",
                "ch2.matches_gstools_on_real_data", "ch2.faster_than_gstools"):
        assert cid in REGISTRY


def test_rules_evaluate():
    assert check_rule("abs(measured - paper) <= 0.1", 1.05, paper=1.0)
    assert not check_rule("abs(measured - paper) <= 0.1", 1.2, paper=1.0)
    assert check_rule("0.9 <= min(measured) and max(measured) <= 0.99", [0.93, 0.95])


@pytest.mark.parametrize("rule", ["__import__('os')", "measured.__class__", "open('x')", "[x for x in measured]"])
def test_unsafe_rules_are_refused(rule):
    with pytest.raises(ValueError):
        Claim(id="chX.bad", source="-", statement="-", rule=rule)


def test_status_depends_on_kind():
    prop = evaluate("ch2.fit_recovers_n_pl", 0.05)
    assert prop["status"] == "holds"
    assert evaluate("ch2.fit_recovers_n_pl", 0.5)["status"] == "fails"


def test_nan_or_missing_measurement_never_passes():
    assert evaluate("ch2.fit_recovers_n_pl", float("nan"))["status"] == "fails"
    assert evaluate("ch2.fit_recovers_n_pl", None)["status"] == "fails"


def test_unknown_claim_is_an_error():
    with pytest.raises(KeyError, match="not in the registry"):
        evaluate("ch9.nope", 1.0)


def test_write_stage_validates(tmp_path):
    good = evaluate("ch2.lemma3_convex", True)
    write_stage(tmp_path / "c.json", [good])
    with pytest.raises(ValueError):
        write_stage(tmp_path / "d.json", [{**good, "status": "maybe"}])
    assert not (tmp_path / "d.json").exists()
    assert claims.STATUSES == ("reproduced", "not reproduced", "holds", "fails")
