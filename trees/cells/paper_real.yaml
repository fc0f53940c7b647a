# yaml-language-server: $schema=../../schemas/cell.schema.json
#
# The paper's bimanual cell on its hardware (docs/cells.md). The addresses are placeholders:
# put your own, then check every device answers with `bt-cell probe trees/cells/paper_real.yaml`.
#
#   bt-run trees/pin_insertion.yaml --cell trees/cells/paper_real.yaml --validate
#
# NOT YET REAL: the arms (Denso RC8 over b-CAP) and the tracker (OptiTrack over NatNet) have
# no drivers yet (the next issue adds the `bcap` and `natnet` backends), so they are mock
# devices here; the wrist sensors and the grippers are real.
name: paper bimanual cell (hardware)
devices:
  left:
    arm: mock                              # next: {bcap: {address: 192.168.0.1}}
    ft:
      netft:
        address: 192.168.1.1               # the Net F/T box's factory address
        calibration: auto                  # READCALINFO, then netftapi2.xml
        stale_after_ms: 20                 # RDT at 1 kHz or more: 20 missed records
    gripper:
      robotiq:
        serial: /dev/ttyUSB0               # the USB/RS-485 adapter
        slave_id: 9
        stale_after_ms: 250
    # What hangs after the sensor, for gravity compensation and the tool point (the paper's
    # stack: Gamma, 2F-85 with its coupling; SimConfig::paper has the same figures).
    tool:
      tcp_in_sensor: {xyz: [0.0, 0.0, 0.159]}
      mass: 0.9
      com: [0.0, 0.0, 0.07]
  right:
    arm: mock                              # next: {bcap: {address: 192.168.0.2}}
    ft:
      netft:
        address: 192.168.1.2
        stale_after_ms: 20
    gripper:
      robotiq:
        serial: /dev/ttyUSB1
        slave_id: 9
    tool:
      tcp_in_sensor: {xyz: [0.0, 0.0, 0.159]}
      mass: 0.9
      com: [0.0, 0.0, 0.07]
  tracker: mock                            # next: {natnet: {server: 192.168.0.10}}
limits:
  max_force: 30.0
  max_torque: 2.0
