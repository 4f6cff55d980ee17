"""Issue 22, item 6: the receive buffer asked for, the size granted read back, and a
clear line (or exit 2 with ``--require-receive-buffer``) when the kernel grants less."""

import socket
from pathlib import Path

import pytest

pytest.importorskip("pynmea2")

from coursekeeper.nmea.udp_link import RECEIVE_BUFFER, UdpLink  # noqa: E402

RMEM_MAX = int(Path("/proc/sys/net/core/rmem_max").read_text())
TOO_MUCH = 2 * RMEM_MAX + 65536  # more than the kernel may grant


def test_the_granted_size_is_read_back_and_a_shortfall_says_what_to_set():
    with UdpLink(("127.0.0.1", 0), ("127.0.0.1", 9), receive_buffer=65536) as small:
        assert small.receive_buffer_granted == 65536 and small.buffer_warning() is None
    with UdpLink(("127.0.0.1", 0), ("127.0.0.1", 9), receive_buffer=TOO_MUCH) as link:
        assert link.receive_buffer == TOO_MUCH
        assert link.receive_buffer_granted == RMEM_MAX  # capped at net.core.rmem_max
        warning = link.buffer_warning()
    assert "\n" not in warning and str(TOO_MUCH) in warning and str(RMEM_MAX) in warning
    assert f"sysctl -w net.core.rmem_max={TOO_MUCH}" in warning


def test_the_buffer_granted_holds_what_its_size_promises():
    """Linux charges each small datagram 832 bytes against twice the size granted: a
    buffer of B bytes holds 2 B / 832 datagrams (RECEIVE_BUFFER's docstring: 4 MiB hold
    10,082), counted by filling one without reading."""
    size = 106496
    with UdpLink(("127.0.0.1", 0), ("127.0.0.1", 9), receive_buffer=size) as link:
        tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        with tx:
            for _ in range(1000):
                tx.sendto(b"$IIHDT,123.456,T*00\r\n$IIROT,-1.234,A*00\r\n", link.address)
        held = len(link.receive())
    assert held == pytest.approx(2 * size / 832, abs=2)
    assert 2 * RECEIVE_BUFFER // 832 == 10082


def test_cli_warns_in_one_line_or_refuses_with_exit_2(capsys):
    from coursekeeper.apps.cli import main

    argv = ["autopilot", "--listen", "127.0.0.1:0", "--send", "127.0.0.1:9",
            "--receive-buffer", str(TOO_MUCH)]
    assert main([*argv, "--require-receive-buffer"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--require-receive-buffer" in err[0]
    assert "net.core.rmem_max" in err[0]
    assert main([*argv, "--duration", "0.1"]) == 0
    warnings = [x for x in capsys.readouterr().err.splitlines() if "warning: receive" in x]
    assert len(warnings) == 1 and f"net.core.rmem_max={TOO_MUCH}" in warnings[0]
    assert main(["shipsim", "--send", "127.0.0.1:9", "--receive-buffer", "10"]) == 2
    assert "--receive-buffer" in capsys.readouterr().err
