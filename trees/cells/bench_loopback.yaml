# yaml-language-server: $schema=../../schemas/cell.schema.json
#
# A bench cell on loopback: the left wrist sensor (Net F/T) and gripper (2F-85 over an
# RTU-over-TCP link) are real drivers talking to the emulators; everything else is a mock.
# Try the real drivers with no hardware:
#   bt-cell emulate trees/cells/bench_loopback.yaml &        # the emulators, until Ctrl-C
#   bt-cell probe trees/cells/bench_loopback.yaml            # what answers
#   bt-run trees/examples/grasp_release.yaml --cell trees/cells/bench_loopback.yaml
name: bench cell (emulators on loopback)
devices:
  left:
    arm: mock
    ft:
      netft: {address: 127.0.0.1, rdt_port: 49152, calinfo_port: 49151, http_port: 18080}
    gripper:
      robotiq: {tcp: "127.0.0.1:54321"}
    tool:
      tcp_in_sensor: {xyz: [0.0, 0.0, 0.159]}
      mass: 0.9
      com: [0.0, 0.0, 0.07]
  right: {arm: mock, ft: mock, gripper: mock}
  tracker: mock
