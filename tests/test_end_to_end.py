"""``sizecontrol bench end-to-end``: its options and its document (the workloads themselves take
minutes and run only on demand)."""

import pytest

from analysis.cli import main
from analysis.studies import end_to_end


def test_needs_a_baseline_checkout(capsys, tmp_path):
    assert main(["bench", "end-to-end"]) == 2
    assert "`baseline`" in capsys.readouterr().err
    with pytest.raises(Exception, match="`baseline`"):
        end_to_end.end_to_end(str(tmp_path / "missing"))


def test_paper_belongs_to_end_to_end(capsys):
    assert main(["bench", "reduced", "--paper"]) == 2
    assert "`paper`" in capsys.readouterr().err


def test_document_states_ratios_and_the_boundary_check():
    result = {"baseline": "/elsewhere", "sweep": end_to_end.SWEEP, "rows": [
        {"workload": "Fig. 7B sweep", "baseline_s": 300.0, "new_s": 20.0, "ratio": 15.0,
         "runs_per_point": "9.76 -> 4.69", "max_boundary_difference": 6.6e-4,
         "undecided": "0 -> 0"},
        {"workload": "sizecontrol figures --quality draft", "baseline_s": 70.0, "new_s": 14.0,
         "ratio": 5.0}]}
    text = end_to_end.document(result, "sizecontrol bench end-to-end --baseline /elsewhere")
    assert "| Fig. 7B sweep | 300.0 | 20.0 | 15.0x |" in text
    assert "largest boundary difference 0.00066 (tol 0.001)" in text
    assert "| sizecontrol figures --quality draft | 70.0 | 14.0 | 5.0x |" in text
    assert text.rstrip().endswith("`sizecontrol bench end-to-end --baseline /elsewhere`")


def test_max_difference_skips_missing_boundaries():
    a = [{"mu_collapse": 0.1, "mu_unbounded": None}, {"mu_collapse": 0.3, "mu_unbounded": 2.0}]
    b = [{"mu_collapse": 0.1005, "mu_unbounded": 1.0}, {"mu_collapse": 0.3, "mu_unbounded": 2.002}]
    assert end_to_end._max_difference(a, b) == pytest.approx(0.002)
