#!/usr/bin/python3
"""Host-side check of the VM test rig_can_utils: decodes the candump capture of the simulated
board with the DBC (hil/vm/dbc_decode.py, independent of the C++ codec) and checks what the
board answered to can-utils.

Usage: check_rig_capture.py DBC HIL_VM_DIR WORK_DIR   (exit 0 when every check holds)
"""
import math
import os
import sys

BOARD_KIND_SIMULATED = 1
NODE_FAILSAFE = 3
ERROR_HEARTBEAT_LOST = 1


def main(argv):
    dbc, vm_dir, work = argv[1], argv[2], argv[3]
    sys.path.insert(0, vm_dir)
    import dbc_decode  # noqa: E402

    with open(dbc, encoding='utf-8') as f:
        messages = dbc_decode.parse_dbc(f.read())
    with open(os.path.join(work, 'out', 'capture.log'), encoding='utf-8') as f:
        frames = list(dbc_decode.decode_log(messages, f.read()))
    failures = []

    def check(cond, what):
        print(('ok   ' if cond else 'FAIL ') + what)
        if not cond:
            failures.append(what)

    by_name = {}
    for i, fr in enumerate(frames):
        by_name.setdefault(fr['message'], []).append((i, fr['signals']))
    print('decoded: ' + ', '.join(f'{k}={len(v)}' for k, v in sorted(by_name.items(), key=str)))

    tel = [s for _, s in by_name.get('ScaleTelemetry', [])]
    check(len(tel) >= 10, f'ScaleTelemetry frames: {len(tel)} >= 10')
    if tel:
        masses = [s['mass_ug'] for s in tel]
        check(all(math.isfinite(m) for m in masses), 'telemetry mass values are finite')
        check(not any(s['adc_fault'] for s in tel), 'no telemetry frame reports an ADC fault')
        seq_ok = all((b['sequence'] - a['sequence']) % 256 == 1 for a, b in zip(tel, tel[1:]))
        check(seq_ok, 'telemetry sequence counts up by one per frame')
        print(f'     telemetry mass: first {masses[0]:.3f} mg, last {masses[-1]:.3f} mg')

    idents = [(i, s) for i, s in by_name.get('Identity', []) if s['sequence'] == 0x2A]
    check(len(idents) == 1, 'IdentityRequest (seq 0x2A) from cansend answered by one Identity')
    if idents:
        check(idents[0][1]['board_kind'] == BOARD_KIND_SIMULATED, 'Identity says board_kind simulated')
    acks = by_name.get('Ack', [])
    id_ack = [(i, s) for i, s in acks if s['command'] == 0x19 and s['sequence'] == 0x2A]
    check(len(id_ack) == 1 and id_ack[0][1]['result'] == 0, 'IdentityRequest acknowledged ok')
    if idents and id_ack:
        check(idents[0][0] < id_ack[0][0], 'Identity comes before its Ack')

    vib_ack = [(i, s) for i, s in acks if s['command'] == 0x15 and s['sequence'] == 7]
    check(len(vib_ack) == 1 and vib_ack[0][1]['result'] == 0,
          'VibrateContinuous (seq 7) acknowledged ok while the heartbeat enables actuators')
    hb = by_name.get('BoardHeartbeat', [])
    vibrating = [i for i, s in hb if s['vibrating'] == 1]
    check(len(vibrating) >= 1, 'a BoardHeartbeat shows the motor vibrating')

    emerg = [(i, s) for i, s in by_name.get('Emergency', []) if s['error_code'] == ERROR_HEARTBEAT_LOST]
    check(len(emerg) >= 1, 'Emergency heartbeat_lost after cansend stopped the host heartbeat')
    if emerg and vibrating:
        t = emerg[0][0]
        check(t > vibrating[0], 'the failsafe trips after the vibration had started')
        after = [s for i, s in hb if i > t]
        check(len(after) >= 1 and all(s['node_state'] == NODE_FAILSAFE for s in after),
              'BoardHeartbeats after it report node_state failsafe')
        check(all(s['vibrating'] == 0 and s['actuators_enabled'] == 0 for s in after),
              'and the motor is off')
        hb_t = frames[vibrating[-1]]['t_s']
        print(f"     heartbeat_lost {frames[t]['t_s'] - hb_t:.3f} s after the last vibrating heartbeat")
    unknown = [fr for fr in frames if fr['message'] is None]
    check(not unknown, f'every frame on the bus is in the DBC ({len(unknown)} unknown)')
    print(f'{len(frames)} frames decoded; {len(failures)} check(s) failed')
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
