"""Byte-level checks of the Create OI and gyro line protocol modules against hand-written bytes."""

import pytest

from runtime.protocols import create_oi as oi
from runtime.protocols import gyro_line as gl


def test_group_sizes_match_the_manual():
    assert [oi.packet_size(g) for g in range(7)] == [26, 10, 6, 10, 14, 12, 52]
    assert oi.packet_size(19) == 2 and oi.packet_size(7) == 1 and oi.packet_size(35) == 1


def test_manual_stream_example_checksum_includes_header():
    # The manual's example: stream of packet 29 (cliff front left signal) = 525.
    frame = bytes([19, 5, 29, 2, 25, 13, 0, 163])
    assert oi.verify_stream_frame(frame, include_header=True)
    assert not oi.verify_stream_frame(frame, include_header=False)
    assert oi.verify_stream_frame(frame)  # either convention
    # Text convention (header excluded) gives a different byte, also accepted by default.
    alt = frame[:-1] + bytes([(-sum(frame[1:-1])) & 0xFF])
    assert oi.verify_stream_frame(alt) and not oi.verify_stream_frame(alt, include_header=True)


def test_stream_frame_encodes_like_the_manual():
    frame = oi.stream_frame([29, 13], {29: 525, 13: 0})
    assert frame == bytes([19, 5, 29, 2, 13, 13, 0, (-(19 + 5 + 29 + 2 + 13 + 13)) & 0xFF])


def test_drive_builders_and_special_radii():
    assert oi.drive(-200, 500) == bytes([137, 0xFF, 0x38, 0x01, 0xF4])  # manual's example
    assert oi.drive(100, oi.RADIUS_STRAIGHT) == bytes([137, 0, 100, 0x80, 0x00])
    assert oi.drive(100, oi.RADIUS_STRAIGHT_ALT) == bytes([137, 0, 100, 0x7F, 0xFF])
    assert oi.drive_direct(-100, 200) == bytes([145, 0xFF, 0x9C, 0x00, 0xC8])
    assert oi.wheel_velocities(200, 0x8000) == (200, 200)
    assert oi.wheel_velocities(200, 0x7FFF) == (200, 200)
    assert oi.wheel_velocities(100, 1) == (-100, 100)  # CCW in place
    assert oi.wheel_velocities(100, -1) == (100, -100)
    left, right = oi.wheel_velocities(100, 500)  # turning left: right wheel faster
    assert right > 100 > left
    assert oi.wheel_velocities(900, 0x8000) == (500, 500)


def test_encode_saturates_and_decode_group6():
    data = oi.encode_packet(6, {19: 40000, 20: -40000, 22: 16000, 35: 2})
    assert len(data) == 52
    vals = oi.decode_packet(6, data)
    assert vals[19] == 32767 and vals[20] == -32768 and vals[22] == 16000 and vals[35] == 2
    assert oi.encode_packet(19, {19: -2}) == b"\xff\xfe"


def test_command_length():
    assert oi.command_length(bytes([137, 0, 0])) == 5
    assert oi.command_length(bytes([140, 0])) is None
    assert oi.command_length(bytes([140, 0, 3])) == 9
    assert oi.command_length(bytes([148, 2])) == 4
    assert oi.command_length(bytes([7])) == -1


def test_stream_parser_resyncs_over_garbage_and_bad_checksum():
    good = oi.stream_frame([7, 19], {7: 3, 19: -5})
    bad = bytearray(good)
    bad[-1] ^= 0x55
    p = oi.StreamParser(expected_ids=[7, 19])
    out = list(p.feed(b"\x13\x00garbage" + bytes(bad) + good[:4]))
    out += list(p.feed(good[4:] + good))
    assert out == [{7: 3, 19: -5}, {7: 3, 19: -5}]
    assert p.stats.bad_checksum >= 1


def test_gyro_line_round_trip_and_exact_bytes():
    s = gl.GyroSample(seq=7, t_us=1234567, raw_z=-144, raw_temp=-13200)
    line = gl.format_line(s)
    payload = b"GZ,7,1234567,-144,-13200"
    c = 0
    for b in payload:
        c ^= b
    assert line == b"$" + payload + b"*" + f"{c:02X}".encode() + b"\r\n"
    back = gl.parse_line(line)
    assert back == s and back.temperature_c == pytest.approx(35.0)
    assert back.rate_dps == pytest.approx(-144 / 14.375)


def test_gyro_line_rejects_corruption():
    line = bytearray(gl.format_line(gl.GyroSample(1, 2, 300, 0)))
    line[5] = ord("9") if line[5] != ord("9") else ord("8")
    with pytest.raises(gl.LineError):
        gl.parse_line(bytes(line))
    with pytest.raises(gl.LineError):
        gl.parse_line(b"$GZ,1,2,300*00")


def test_gyro_reader_banner_and_samples():
    r = gl.LineReader()
    data = b"".join(gl.banner_lines(100)) + gl.format_line(gl.GyroSample(0, 0, 1, 2))
    kinds = [k for k, _ in r.feed(data[:30])] + [k for k, _ in r.feed(data[30:] + b"x" * 100)]
    assert kinds[:3] == ["banner", "info", "sample"] and kinds[-1] == "error"
    assert gl.parse_banner(gl.banner_lines(50)[0]).rate_hz == 50
    assert gl.seq_gap(65535, 1) == 1


def test_frame_encoder_matches_the_reference_functions():
    vals = {7: 3, 19: -40000, 20: 17, 22: 15000, 35: 2, 29: 525, 13: 0}
    for ids in ([7, 19, 20], [6], [29, 13], [0, 35, 2]):
        enc = oi.FrameEncoder(ids)
        assert enc.frame(vals) == oi.stream_frame(ids, vals)
        assert enc.data(vals) == b"".join(oi.encode_packet(p, vals) for p in ids)
    assert oi.FrameEncoder([29, 13]).frame({29: 525}) == bytes([19, 5, 29, 2, 13, 13, 0, 0xAF])


def test_sketch_prints_what_the_protocol_module_parses():
    from pathlib import Path

    import runtime

    ino = Path(runtime.__file__).parent / "firmware" / "itg3200_gyro" / "itg3200_gyro.ino"
    src = ino.read_text()
    # the sample line: payload format, "$payload*XX\r\n" framing, XOR checksum
    assert '"GZ,%u,%lu,%d,%d"' in src and r'"$%s*%02X\r\n"' in src and "c ^= " in src
    # the banner, split across Serial.print calls in the sketch
    first, second = (b.decode().rstrip("\r\n") for b in gl.banner_lines(100))
    assert '"# ITG3200 gyro v1 rate_hz="' in src and "#define RATE_HZ        100" in src
    assert first.endswith(" lsb_per_dps=14.375 dlpf_hz=42 fs=2000")
    assert '" lsb_per_dps=14.375 dlpf_hz=42 fs=2000"' in src and f'"{second}"' in src
    # the registers: sample rate divider, DLPF/full scale, power management, data
    for reg in ("0x15", "0x16", "0x3E", "0x1B", "0x1D", "0x68"):
        assert reg in src
    assert "#include <Wire.h>" in src and "115200" in src and str(gl.GYRO_BAUD) == "115200"
