"""A live session on a WAV played at real-time pace: each frame printed as it goes out, with
its capture-to-emit latency (the Python twin of crates/pipeline/examples/live_wav.rs).

    python crates/python/examples/live_wav.py FILE.wav [DELAY_MS]     # default 150 ms

prints one tab-separated line per frame on standard output, after a header line:
`frame time from to offset phone eyes emotion provenance latency_ms`, the fields
`xsheet live --input FILE.wav` writes as JSON; the latency summary goes to standard error.
"""

import sys

import xsheet


def main() -> int:
    if len(sys.argv) < 2:
        print("usage: live_wav.py FILE.wav [DELAY_MS]", file=sys.stderr)
        return 2
    delay_ms = float(sys.argv[2]) if len(sys.argv) > 2 else 150.0
    try:
        session = xsheet.live(sys.argv[1], delay_ms=delay_ms)
    except xsheet.Error as e:
        print(f"live_wav: error: {e}", file=sys.stderr)
        return 1
    print("frame\ttime\tfrom\tto\toffset\tphone\teyes\temotion\tprovenance\tlatency_ms", flush=True)
    with session:
        for lf in session:
            f = lf.frame
            latency = "-" if lf.latency_ms is None else f"{lf.latency_ms:.1f}"
            print(f"{lf.index}\t{lf.time:.6f}\t{f.from_key}\t{f.to_key}\t{f.offset}\t{f.phone}\t"
                  f"{f.eyes}\t{f.emotion or '-'}\t{lf.provenance}\t{latency}", flush=True)
        stats = session.stop()
    print(f"{stats['frames']} frames; latency p50 {stats['latency_p50_ms']:.1f} ms, "
          f"p95 {stats['latency_p95_ms']:.1f} ms, max {stats['latency_max_ms']:.1f} ms; "
          f"{stats['overruns']} overruns; {stats['ahead_of_audio']} frames sent ahead of their audio",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
