# yaml-language-server: $schema=../../schemas/cell.schema.json
#
# Unscripted mock devices (driver-mock): arms move, nothing is touched, nothing is seen.
# For checking a tree's structure and timing without physics.
name: dry-run mock cell
devices:
  left: {arm: mock, gripper: mock, ft: mock}
  right: {arm: mock, gripper: mock, ft: mock}
  tracker: mock
