"""`dockassist demo`: the docking demo. The chair starts in front of a dining table with four
chairs around it (scene table_4_chairs, viewpoint 0), perceives the table with its simulated
Kinect, picks the nearest free docking location, plans, drives and docks under the table edge.
It prints the result and writes DIR/demo.png (the episode from above, with the speed profile)
and DIR/demo.gif (the animation). Exit status 0 when the chair docked without touching anything.
"""

from __future__ import annotations

import sys

from assist.experiments._args import seed_arg
from assist.commands._episode import run_one, summary_lines, write_pictures
from assist.outputs import output_folder

DEMO_SCENE = "table_4_chairs"
DEMO_VIEW = "0"


def register(sub):
    p = sub.add_parser("demo", help="the docking demo: perceive a table, dock under it, draw and animate the episode",
                       description=" ".join(__doc__.split()).removeprefix("`dockassist demo`: "))
    p.add_argument("--out", default="out", metavar="DIR", help="folder for demo.png and demo.gif (default ./out)")
    p.add_argument("--seed", type=seed_arg(), default=0, metavar="N",
                   help="seed of the sensor noise and of perception (default 0)")
    p.set_defaults(func=run)


def run(args) -> int:
    out = output_folder(args.out)  # before the episode: a bad folder fails in a second, not after it
    print(f"dockassist demo: docking at a table ({DEMO_SCENE}, viewpoint {DEMO_VIEW}, seed {args.seed}); "
          "progress follows", file=sys.stderr, flush=True)
    result, scene, truth, stack, where, perception = run_one(DEMO_SCENE, DEMO_VIEW, args.seed, None, None, quiet=False)
    print("\n".join(summary_lines(result, scene, where, perception, args.seed)))
    written = write_pictures(result, scene, truth, stack.chair, str(out / "demo.png"), str(out / "demo.gif"),
                             subtitle=f"{where}, {perception}, seed {args.seed}")
    print(f"pictures: {written[0]} (the episode from above) and {written[1]} (animation)")
    if not result.success:
        why = "it touched something" if result.outcome == "docked" else f"{result.outcome}: {result.reason}"
        print(f"dockassist demo: the chair did not dock cleanly ({why}); the pictures show what happened",
              file=sys.stderr)
        return 1
    return 0
