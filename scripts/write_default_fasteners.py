"""Write the default bay (pin_snake/task/data/default_bay.json, the defaults of BaySpec) and its
fasteners at 25 mm pitch (pin_snake/task/data/default_fasteners.json).

    python scripts/write_default_fasteners.py            # write both files
    python scripts/write_default_fasteners.py --check    # exit 1 if the committed files differ
"""

from __future__ import annotations

import argparse
import json
import sys

from pin_snake.task import BaySpec, fasteners
from pin_snake.task.bay import DEFAULT_BAY_PATH
from pin_snake.task.fasteners import DEFAULT_FASTENERS_PATH, fasteners_to_json

PITCH = 0.025


def texts() -> dict:
    """{path: the text it should hold}."""
    spec = BaySpec()
    bay = json.dumps(spec.to_dict(), indent=2, sort_keys=True) + "\n"
    return {
        DEFAULT_BAY_PATH: bay,
        DEFAULT_FASTENERS_PATH: fasteners_to_json(spec, fasteners(spec, PITCH), PITCH),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    args = ap.parse_args(argv)
    bad = 0
    for path, text in texts().items():
        if args.check:
            if not path.exists() or path.read_text() != text:
                print(f"{path} differs from its regeneration", file=sys.stderr)
                bad = 1
        else:
            path.write_text(text)
            print(f"wrote {path}")
    return bad


if __name__ == "__main__":
    sys.exit(main())
