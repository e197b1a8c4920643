# GitHub Actions: regenerate the robot's operational-space code on every change and fail
# on drift. Copy to .github/workflows/ in the repository that holds the robot description
# and its generated folder, and adjust ROBOT_URDF, ROBOT_DIR and ROBOT_OPTIONS.
name: osc-codegen
on:
  push:
  pull_request:
env:
  ROBOT_URDF: robot/panda.urdf
  ROBOT_DIR: controller/generated/panda
  ROBOT_OPTIONS: --tip panda_hand_tcp --lock panda_finger_joint1 panda_finger_joint2
  # The same osc-codegen (and so the same casadi and pin) that made ROBOT_DIR:
  # the output is byte-for-byte reproducible only with the same versions.
  OSC_CODEGEN: osc-codegen==0.1.0  # or "osc-codegen @ git+https://...@TAG" for a checkout
jobs:
  drift:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Install osc-codegen
        run: python -m pip install "$OSC_CODEGEN"
      - name: Regenerate (--check) and verify against Pinocchio
        # check-robot.sh is examples/ci/check-robot.sh of osc-codegen; copy it beside this file.
        run: sh .github/workflows/check-robot.sh "$ROBOT_URDF" "$ROBOT_DIR" $ROBOT_OPTIONS
      - name: Build the controller against the generated folder
        run: cc -std=c99 -Wall -Wextra -Werror -pedantic -O2 -I "$ROBOT_DIR" -c "$ROBOT_DIR"/*.c
