"""The golden comparison itself: a few ulps pass, anything else fails."""

from golden_compare import differences


def test_numbers_a_few_ulps_apart_match_and_anything_else_does_not():
    golden = "pair_coeff 1 1 hertz/material 7e10 0.43628776268675074 0.28 # Scenario: d774135752"
    golden += "3e0513\n"
    assert not differences(golden.replace("0.43628776268675074", "0.4362877626867508"), golden)
    assert differences(golden.replace("0.43628776268675074", "0.4362877627"), golden)
    assert differences(golden.replace("hertz", "hooke"), golden)
    assert differences(golden.replace("0.28", "0.28 0.3"), golden)
    assert not differences(golden.replace("d7741357523e0513", "0f5de3f4a67a5ba6"), golden)
