"""``osc-codegen verify DIR --urdf URDF``: the Pinocchio comparison on an existing folder."""

from __future__ import annotations

import re

from osc_codegen.cli import main
from osc_codegen.examples import EXAMPLES, example_urdf

UR5 = example_urdf(EXAMPLES["ur5"].urdf)


def test_verify_prints_a_row_per_function_and_passes(generator, capsys):
    g = generator.example("ur5")
    assert main(["verify", str(g.folder), "--urdf", str(UR5), "--samples", "40"]) == 0
    printed = capsys.readouterr().out
    for key, entry in g.package.manifest["functions"].items():
        recorded = f"{entry['error_at_generation']:.1e}"  # what generation measured, beside verify's own
        assert re.search(rf"ur5_{key}\s+\d+\s+\d+\s+0\s+\S+\s+{re.escape(recorded)}\s+ok$", printed, re.M), key
    assert re.search(r"cond\(M\) median \S+, largest \S+, cond\(Omega\) median \S+, largest \S+", printed)
    assert "all 14 functions within 1e-09" in printed


def test_verify_fails_and_names_the_functions_when_the_urdf_changed(generator, capsys, tmp_path):
    text = UR5.read_text()
    heavier = re.sub(r'mass value="([0-9.]+)"', lambda m: f'mass value="{float(m.group(1)) * 1.01}"', text, count=3)
    assert heavier != text
    urdf = tmp_path / "ur5.urdf"
    urdf.write_text(heavier)
    assert main(["verify", str(generator.example("ur5").folder), "--urdf", str(urdf), "--samples", "20"]) == 1
    captured = capsys.readouterr()
    assert "not the file" in captured.err and "functions outside 1e-09" in captured.err
    assert re.search(r"ur5_lambda\s+.*FAIL$", captured.out, re.M)
    assert re.search(r"ur5_jtf\s+.*ok$", captured.out, re.M)  # kinematics unchanged


def test_verify_refuses_a_model_with_other_joints(generator, capsys):
    folder = generator.example("ur5").folder
    assert main(["verify", str(folder), "--urdf", str(UR5), "--lock", "wrist_3_joint"]) == 1
    err = capsys.readouterr().err
    assert "was generated for the joints" in err and "wrist_3_joint" in err


def test_verify_of_a_folder_without_manifest_fails(capsys, tmp_path):
    assert main(["verify", str(tmp_path), "--urdf", str(UR5)]) == 1
    assert "expected one osc-codegen manifest" in capsys.readouterr().err
