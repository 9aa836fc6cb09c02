#!/usr/bin/python3
"""Decodes a candump log (`candump -L` format) with a DBC file, independently of the C++ codec.

Usage: dbc_decode.py DBC CAPTURE     prints one JSON object per frame:
       {"t_s": ..., "id": 0x.., "message": NAME, "signals": {NAME: value, ...}}
Frames whose id the DBC does not define are printed with "message": null.

Supports what classic CAN DBC files use: BO_ (standard ids), SG_ with Intel (@1) and
Motorola (@0) byte order, signed (-) and unsigned (+) raw values, factor and offset.
Exit status 2 when the DBC or the capture cannot be read or parsed.
"""
import json
import re
import sys

BO_RE = re.compile(r'^BO_\s+(\d+)\s+(\w+)\s*:\s*(\d+)\s+(\w+)')
SG_RE = re.compile(r'^\s*SG_\s+(\w+)\s*(?:\w+\s*)?:\s*(\d+)\|(\d+)@([01])([+-])\s*'
                   r'\(([^,]+),([^)]+)\)\s*\[([^|]*)\|([^\]]*)\]\s*"([^"]*)"')
LOG_RE = re.compile(r'^\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]+)#([0-9A-Fa-f]*)\s*$')


def parse_dbc(text):
    """Returns {id: (name, dlc, [signal dicts])}."""
    messages = {}
    current = None
    for line in text.splitlines():
        m = BO_RE.match(line)
        if m:
            can_id = int(m.group(1)) & 0x1FFFFFFF
            current = (m.group(2), int(m.group(3)), [])
            messages[can_id] = current
            continue
        m = SG_RE.match(line)
        if m and current is not None:
            current[2].append({
                'name': m.group(1), 'start': int(m.group(2)), 'length': int(m.group(3)),
                'intel': m.group(4) == '1', 'signed': m.group(5) == '-',
                'factor': float(m.group(6)), 'offset': float(m.group(7)), 'unit': m.group(10),
            })
            continue
        if not line.startswith((' ', '\t')):
            current = None if not line.startswith('BO_') else current
    return messages


def raw_value(data, sig):
    length = sig['length']
    if sig['intel']:
        value = int.from_bytes(data, 'little')
        raw = (value >> sig['start']) & ((1 << length) - 1)
    else:
        # Motorola: start is the MSB's bit number in the DBC's sawtooth numbering.
        raw = 0
        bit = sig['start']
        for _ in range(length):
            byte, offset = divmod(bit, 8)
            b = (data[byte] >> offset) & 1 if byte < len(data) else 0
            raw = (raw << 1) | b
            bit = bit - 1 if offset != 0 else bit + 15
    if sig['signed'] and raw & (1 << (length - 1)):
        raw -= 1 << length
    return raw


def decode_frame(messages, can_id, data):
    entry = messages.get(can_id)
    if entry is None:
        return None, {}
    name, _dlc, signals = entry
    out = {}
    for sig in signals:
        if sig['start'] + (sig['length'] if sig['intel'] else 0) > 8 * len(data) and sig['intel']:
            continue  # signal not present in a shorter frame
        value = raw_value(data, sig) * sig['factor'] + sig['offset']
        out[sig['name']] = value
    return name, out


def decode_log(messages, text):
    for line in text.splitlines():
        m = LOG_RE.match(line.strip())
        if not m:
            continue
        can_id = int(m.group(3), 16)
        data = bytes.fromhex(m.group(4))
        name, signals = decode_frame(messages, can_id, data)
        yield {'t_s': float(m.group(1)), 'id': can_id, 'dlc': len(data), 'message': name,
               'signals': signals}


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    try:
        with open(argv[1], encoding='utf-8', errors='replace') as f:
            messages = parse_dbc(f.read())
        with open(argv[2], encoding='utf-8') as f:
            log = f.read()
    except OSError as e:
        print(f'dbc_decode: {e}', file=sys.stderr)
        return 2
    if not messages:
        print(f'dbc_decode: no BO_ messages in {argv[1]}', file=sys.stderr)
        return 2
    for frame in decode_log(messages, log):
        print(json.dumps(frame))
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
