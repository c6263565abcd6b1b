"""The Meshcat server process started by :func:`adaptive_rfpt.visualization.start_server`.

Run as a script (``python _server_main.py [--web-port N] [--zmq-url URL]``), so
the child does not import adaptive_rfpt. It serves Meshcat's viewer on
localhost via ``meshcat.servers.zmqserver.ZMQWebSocketBridge`` and prints
``zmq_url=...`` and ``web_url=...`` once listening, or one ``error=...`` line
and exits with status 2 when a port is taken. With ``--parent-pid`` it also
exits when that process is gone (even killed without a chance to stop it).
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time

# Running as a script puts this folder first on sys.path, where its modules
# (camera.py, server.py, ...) could shadow libraries of the same name.
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE]


def _exit_with_parent(parent_pid: int, period: float = 0.5) -> None:
    """End this process once it no longer is ``parent_pid``'s child."""

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(period)
        os._exit(0)

    threading.Thread(target=watch, daemon=True).start()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--web-port", type=int, default=None)
    parser.add_argument("--zmq-url", default=None)
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--parent-pid", type=int, default=None)
    args = parser.parse_args(argv)
    if args.parent_pid is not None:
        _exit_with_parent(args.parent_pid)

    import zmq
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    try:
        bridge = ZMQWebSocketBridge(zmq_url=args.zmq_url, host=args.host, port=args.web_port)
    except zmq.ZMQError as exc:
        print(f"error=cannot listen for ZeroMQ commands at {args.zmq_url}: {exc}", flush=True)
        return 2
    except OSError as exc:
        print(
            f"error=cannot serve the viewer on {args.host} port {args.web_port}: {exc}",
            flush=True,
        )
        return 2
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
