"""Write docs/schema.md from the key table (nhplan.config.keys, via nhplan.config.schema_doc).

python scripts/gen_schema_docs.py          # rewrite docs/schema.md
python scripts/gen_schema_docs.py --check  # exit 1 when docs/schema.md is out of date
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from nhplan.config.schema_doc import schema_markdown

PAGE = Path(__file__).resolve().parent.parent / "docs" / "schema.md"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="only compare, do not write")
    args = p.parse_args()
    text = schema_markdown()
    if args.check:
        same = PAGE.is_file() and PAGE.read_text(encoding="utf-8") == text
        print(f"{PAGE}: {'up to date' if same else 'OUT OF DATE (run without --check)'}")
        return 0 if same else 1
    PAGE.write_text(text, encoding="utf-8")
    print(f"wrote {PAGE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
