"""Capacity of the real-time NMEA autopilot under a datagram flood, by receive buffer.

Usage::

    python bench/bench_nmea_capacity.py                # indented JSON on stdout
    python bench/bench_nmea_capacity.py --quick        # 1 s runs (a smoke test)
    python bench/bench_nmea_capacity.py --rates 10000 20000 --seconds 3

Runs ``run_autopilot`` (ASMC, 20 Hz, the real clock) on a loopback ``UdpLink`` while a
separate process floods it with one-sentence datagrams (valid ``HDT`` and ``ROT``
alternating, in bursts every millisecond) at each rate, for each receive buffer asked
for: 212992 bytes (what a stock Debian kernel grants: ``net.core.rmem_max`` 212992, the
size asked for capped there) and :data:`~coursekeeper.nmea.udp_link.RECEIVE_BUFFER`
(4 MiB, which needs ``rmem_max`` >= 4194304). For each run: datagrams sent, read,
lost (sent minus read after a final drain), the rate kept up with, and the lateness of
the ticks against their schedule (median, 99th percentile, largest; ms). The flood
comes from another process, as on a ship (a flooder thread would share the GIL).

Times depend on the machine (named in the output) and its load: compare the two buffers
in the same run, not numbers across machines.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import socket
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

STOCK_BUFFER = 212992
"""``net.core.rmem_default`` and ``rmem_max`` of a stock Debian kernel, bytes."""


def _flood(address, rate, seconds, ready, sent):
    """Send ``rate`` datagrams/s to ``address`` for ``seconds``, in 1 ms bursts."""
    from coursekeeper.nmea.sentences import ship_sentences

    lines = [(s + "\r\n").encode() for s in ship_sentences(0.01, 0.0, 0.0)[:2]]
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    tx.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 22)
    ready.wait()
    start, n, total = time.perf_counter(), 0, int(rate * seconds)
    while n < total:
        due = min(int((time.perf_counter() - start) * rate), total)
        while n < due:
            try:
                tx.sendto(lines[n % 2], address)
            except OSError:  # a full send buffer: counts as sent and lost
                pass
            n += 1
        time.sleep(0.001)
    sent.value = n
    tx.close()


def run_once(rate: float, seconds: float, buffer: int) -> dict:
    """One flood against one receive buffer; the counts and tick lateness."""
    from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot
    from coursekeeper.nmea.autopilot import NmeaAutopilot
    from coursekeeper.nmea.realtime import run_autopilot
    from coursekeeper.nmea.udp_link import UdpLink
    from coursekeeper.ship.vessel import NAVAL_VESSEL

    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    link = UdpLink(("127.0.0.1", 0), sink.getsockname(), receive_buffer=buffer)
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(NAVAL_VESSEL.steering_model()),
                          setpoint=0.0)
    ready, sent = mp.Event(), mp.Value("q", 0)
    flooder = mp.Process(target=_flood, args=(link.address, rate, seconds, ready, sent))
    flooder.start()
    ticks = []
    time.sleep(0.3)  # the flooder is up
    ready.set()
    run_autopilot(pilot, link, rate=20.0, duration=seconds + 0.5,
                  on_tick=lambda t, p: ticks.append(t))
    flooder.join()
    time.sleep(0.05)
    list(link.receive_from())  # what is still queued was not lost
    t = np.array(ticks)
    late = 1e3 * (t - np.floor(t * 20.0 + 1e-9) / 20.0)
    result = {"rate": rate, "seconds": seconds, "buffer_asked": buffer,
              "buffer_granted": link.receive_buffer_granted, "sent": int(sent.value),
              "read": link.received, "lost": int(sent.value) - link.received,
              "errors": pilot.errors, "ticks": len(ticks),
              "late_ms_median": round(float(np.median(late)), 2),
              "late_ms_p99": round(float(np.percentile(late, 99)), 2),
              "late_ms_max": round(float(late.max()), 2)}
    result["kept_up"] = round(result["read"] / seconds)
    link.close()
    sink.close()
    return result


def main(argv=None) -> None:
    """Run the floods and print JSON."""
    from coursekeeper.nmea.udp_link import RECEIVE_BUFFER

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rates", type=float, nargs="+", default=[5000, 10000, 20000])
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--json", action="store_true", help="one line")
    args = parser.parse_args(argv)
    seconds = 1.0 if args.quick else args.seconds
    runs = [run_once(rate, seconds, buffer) for rate in args.rates
            for buffer in (STOCK_BUFFER, RECEIVE_BUFFER)]
    by = {(r["rate"], r["buffer_asked"]): r for r in runs}
    ratios = {f"{rate:g}/s": {  # share of the datagrams read, and stock against 4 MiB
        "read share, stock": round(by[rate, STOCK_BUFFER]["read"]
                                   / max(by[rate, STOCK_BUFFER]["sent"], 1), 3),
        "read share, 4 MiB": round(by[rate, RECEIVE_BUFFER]["read"]
                                   / max(by[rate, RECEIVE_BUFFER]["sent"], 1), 3)}
        for rate in args.rates}
    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo")
                if line.startswith("model name")), platform.machine())
    out = {"machine": {"cpu": cpu,
                       "cores": os.cpu_count(), "python": platform.python_version(),
                       "kernel": platform.release(),
                       "rmem_max": open("/proc/sys/net/core/rmem_max").read().strip()},
           "runs": runs, "ratios": ratios}
    print(json.dumps(out, indent=None if args.json else 2))


if __name__ == "__main__":
    main()
