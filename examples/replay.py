"""Run a short paper scenario and write its 3-D replay as one offline HTML file.

    python examples/replay.py                 # 5 s, writes replay.html here
    python examples/replay.py 2 out.html
Open the file in any browser (no network needed): Controls > Animations plays it.
"""

import sys

from adaptive_rfpt.scenarios import run_scenario
from adaptive_rfpt.visualization import write_replay_html


def main(duration: float = 5.0, path: str = "replay.html"):
    result = run_scenario("paper-lugre-rfpt", duration=duration, log_every=10)
    out = write_replay_html(result, path, ghost=True, fps=30.0)  # ghost: the nominal motion
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB)")
    return out


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 5.0,
         sys.argv[2] if len(sys.argv) > 2 else "replay.html")
