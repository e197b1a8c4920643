"""The command line: what it prints, and how it refuses bad input (one line, exit 1, nothing written)."""

from __future__ import annotations

import json

import pytest

from osc_codegen.cli import main
from osc_codegen.examples import EXAMPLES, example_urdf

from urdfs import random_chain

PANDA = str(example_urdf(EXAMPLES["panda"].urdf))
FINGERS = ["--lock", "panda_finger_joint1", "panda_finger_joint2"]


def _refused(capsys, argv, out, *words):
    code = main(argv + ["--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 1
    assert len(err.splitlines()) == 1 and err.startswith("osc-codegen: error:")
    for word in words:
        assert word in err, err
    assert not out.exists()
    assert not list(out.parent.glob(f".{out.name}*"))  # no staging folder left behind
    return err


def test_example_writes_the_folder_and_reports_operations(capsys, tmp_path):
    out = tmp_path / "ur5"
    assert main(["--example", "ur5", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == ["CMakeLists.txt", "ur5.c", "ur5.h", "ur5.json"]
    manifest = json.loads((out / "ur5.json").read_text())
    for key, entry in manifest["functions"].items():
        assert f"ur5_{key}" in printed and str(entry["ops"]) in printed


def test_issue_command_line_for_panda(capsys, tmp_path):
    out = tmp_path / "panda"
    assert main([PANDA, "--tip", "panda_hand_tcp", *FINGERS, "--out", str(out)]) == 0
    manifest = json.loads((out / "panda.json").read_text())
    assert manifest["nq"] == 7 and manifest["tip"] == "panda_hand_tcp"
    assert {"joint": "panda_finger_joint1", "value": 0.0} in manifest["locked"]


def test_default_output_folder_is_generated_name(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["--example", "ur5"]) == 0
    assert (tmp_path / "generated" / "ur5" / "ur5.h").is_file()


def test_name_option_prefixes_every_symbol(capsys, tmp_path):
    out = tmp_path / "arm"
    assert main(["--example", "ur5", "--name", "arm", "--out", str(out)]) == 0
    header = (out / "arm.h").read_text()
    assert "int arm_lambda(const double *q, double *lambda);" in header and "#define ARM_NQ 6" in header


def test_list_frames_names_tip_candidates(capsys):
    assert main([PANDA, "--list-frames"]) == 0
    frames = capsys.readouterr().out.split()
    assert "panda_hand_tcp" in frames and "panda_link7" in frames


def test_lock_outside_limits_warns_naming_the_joint(capsys, tmp_path):
    assert main([PANDA, "--tip", "panda_hand_tcp", *FINGERS, "--lock", "panda_joint4=1.0",
                 "--out", str(tmp_path / "p")]) == 0
    err = capsys.readouterr().err
    assert "warning" in err and "panda_joint4" in err


def test_missing_file_is_refused(capsys, tmp_path):
    _refused(capsys, [str(tmp_path / "nope.urdf"), "--tip", "x"], tmp_path / "o", "nope.urdf")


def test_unknown_tip_frame_is_refused(capsys, tmp_path):
    _refused(capsys, [PANDA, "--tip", "panda_hand_tc"], tmp_path / "o", "panda_hand_tc", "--list-frames")


def test_unknown_locked_joint_is_refused(capsys, tmp_path):
    _refused(capsys, [PANDA, "--tip", "panda_hand_tcp", "--lock", "elbow"], tmp_path / "o", "'elbow'")


def test_mimic_joint_on_the_chain_is_refused(capsys, tmp_path):
    _refused(capsys, [PANDA, "--tip", "panda_rightfinger", "--lock", "panda_finger_joint1"], tmp_path / "o",
             "panda_finger_joint2", "mimic")


def test_planar_joint_on_the_chain_is_refused(capsys, tmp_path):
    urdf = tmp_path / "p.urdf"
    urdf.write_text(random_chain(6, seed=1, kinds=("revolute", "planar")))
    _refused(capsys, [str(urdf), "--tip", "tip"], tmp_path / "o", "joint2", "planar", "--lock")


def test_too_few_joints_for_a_six_d_task_is_refused(capsys, tmp_path):
    urdf = tmp_path / "short.urdf"
    urdf.write_text(random_chain(4, seed=1))
    _refused(capsys, [str(urdf), "--tip", "tip"], tmp_path / "o", "4 moving joints", "--task")


def test_unknown_task_axis_is_refused(capsys, tmp_path):
    _refused(capsys, ["--example", "ur5", "--task", "x,y,w"], tmp_path / "o", "--task", "rx")


def test_armature_of_a_joint_off_the_chain_is_refused(capsys, tmp_path):
    _refused(capsys, ["--example", "panda", "--armature", "panda_finger_joint1=0.1"], tmp_path / "o",
             "panda_finger_joint1")


def test_malformed_xml_is_refused(capsys, tmp_path):
    urdf = tmp_path / "broken.urdf"
    urdf.write_text('<robot name="r"><link name="a"></robot>')
    _refused(capsys, [str(urdf), "--tip", "a"], tmp_path / "o", "broken.urdf", "XML")


def test_bad_lock_value_is_refused(capsys, tmp_path):
    _refused(capsys, [PANDA, "--tip", "panda_hand_tcp", "--lock", "panda_joint1=abc"], tmp_path / "o", "abc")


def test_failed_run_leaves_previous_output_intact(capsys, tmp_path):
    out = tmp_path / "ur5"
    assert main(["--example", "ur5", "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert main(["--example", "ur5", "--tip", "no_such_frame", "--out", str(out)]) == 1
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


@pytest.mark.parametrize("name", ["1arm", "a-b", ""])
def test_name_that_is_not_a_c_identifier_is_refused(capsys, tmp_path, name):
    _refused(capsys, ["--example", "ur5", "--name", name], tmp_path / "o", "C identifier")


def test_check_is_quiet_and_zero_when_the_folder_is_up_to_date(capsys, tmp_path):
    out = tmp_path / "ur5"
    assert main(["--example", "ur5", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["--example", "ur5", "--out", str(out), "--check"]) == 0
    assert "up to date" in capsys.readouterr().out


def test_check_prints_a_diff_and_exits_one_on_drift_without_writing(capsys, tmp_path):
    out = tmp_path / "ur5"
    assert main(["--example", "ur5", "--out", str(out)]) == 0
    header = out / "ur5.h"
    header.write_text(header.read_text().replace("#define UR5_NQ 6", "#define UR5_NQ 7"))
    (out / "stray.txt").write_text("x\n")
    capsys.readouterr()
    assert main(["--example", "ur5", "--out", str(out), "--check"]) == 1
    printed = capsys.readouterr().out
    assert "-#define UR5_NQ 7" in printed and "+#define UR5_NQ 6" in printed and "stray.txt" in printed
    assert "#define UR5_NQ 7" in header.read_text()  # --check never writes


def test_check_of_a_missing_folder_fails(capsys, tmp_path):
    assert main(["--example", "ur5", "--out", str(tmp_path / "none"), "--check"]) == 1
    assert not (tmp_path / "none").exists()


def test_output_folder_that_is_a_symlink_is_refused(capsys, tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (real / "keep.txt").write_text("kept")
    link = tmp_path / "link"
    link.symlink_to(real, target_is_directory=True)
    assert main(["--example", "ur5", "--out", str(link)]) == 1
    assert "symbolic link" in capsys.readouterr().err
    assert [p.name for p in real.iterdir()] == ["keep.txt"] and link.is_symlink()


def test_output_path_that_is_a_file_is_refused(capsys, tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    assert main(["--example", "ur5", "--out", str(target)]) == 1
    assert "not a folder" in capsys.readouterr().err and target.read_text() == "x"


def test_report_lists_every_function_and_check_stays_clean(capsys, tmp_path):
    out = tmp_path / "ur5"
    assert main(["--example", "ur5", "--out", str(out), "--report"]) == 0
    report = (out / "REPORT.md").read_text()
    manifest = json.loads((out / "ur5.json").read_text())
    for entry in manifest["functions"].values():
        traced = ("DH-like frames" if entry["frames"] == "dh" else "URDF frames") + (
            "" if entry["compliance_columns"] is None else f", {entry['compliance_columns']} columns")
        assert f"| `{entry['symbol']}` | {entry['ops']} | {traced} |" in report
    assert "`shoulder_pan_joint`" in report and "LOCAL_WORLD_ALIGNED" in report
    capsys.readouterr()
    assert main(["--example", "ur5", "--out", str(out), "--report", "--check"]) == 0
    assert main(["--example", "ur5", "--out", str(out), "--check"]) == 1  # without --report it would drop the file


def test_quiet_prints_nothing_and_still_writes(capsys, tmp_path):
    out = tmp_path / "ur5"
    assert main(["--example", "ur5", "--out", str(out), "--quiet"]) == 0
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""
    assert (out / "ur5.c").is_file()


def test_stage_times_stay_off_when_stderr_is_not_a_terminal(capsys, tmp_path):
    assert main(["--example", "ur5", "--out", str(tmp_path / "ur5")]) == 0
    assert "tracing" not in capsys.readouterr().err


def test_stage_times_show_on_a_terminal(capsys, tmp_path, monkeypatch):
    import sys

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert main(["--example", "ur5", "--out", str(tmp_path / "ur5")]) == 0
    err = capsys.readouterr().err
    assert "tracing the recursions (6 joints) ..." in err and " s\n" in err


def test_functions_option_generates_only_those(capsys, tmp_path):
    import subprocess

    from osc_codegen.runtime import STRICT_FLAGS

    out = tmp_path / "ur5"
    assert main(["--example", "ur5", "--out", str(out), "--functions", "osc,pose,joint_gravity"]) == 0
    manifest = json.loads((out / "ur5.json").read_text())
    assert sorted(manifest["functions"]) == ["joint_gravity", "osc", "pose"]
    header = (out / "ur5.h").read_text()
    assert "ur5_osc(" in header and "ur5_lambda(" not in header
    subprocess.run(["gcc", *STRICT_FLAGS, "-c", str(out / "ur5.c"), "-o", str(tmp_path / "ur5.o")], check=True)
    capsys.readouterr()
    assert main(["verify", str(out), "--example", "ur5", "--samples", "20"]) == 0
    assert "all 3 functions within" in capsys.readouterr().out


def test_unknown_function_is_refused(capsys, tmp_path):
    _refused(capsys, ["--example", "ur5", "--functions", "osc,inverse_dynamics"], tmp_path / "out",
             "unknown inverse_dynamics")
