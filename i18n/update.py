"""Refresh the translation sources from the code (lupdate) and, with --release, compile them
into the package (lrelease).  Run from anywhere: python i18n/update.py [--release]."""
from __future__ import annotations

import argparse
import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
SOURCES = sorted(str(p.relative_to(ROOT)) for p in [*(ROOT / "assistant").rglob("*.py")]
                 if "translations" not in p.parts)
TS = {"zh_CN": ROOT / "i18n" / "wheeltec_assistant_zh_CN.ts",
      "en": ROOT / "i18n" / "wheeltec_assistant_en.ts"}
QM_DIR = ROOT / "assistant" / "translations"


def tool(name: str) -> str:
    found = shutil.which(f"pyside6-{name}", path=str(pathlib.Path(sys.executable).parent))
    return found or shutil.which(f"pyside6-{name}") or f"pyside6-{name}"


def lupdate(ts: dict[str, pathlib.Path] = TS) -> None:
    for locale, path in ts.items():
        # No source locations: the files change when strings change, not when code moves.
        # English needs only its plural forms (the source text is English).
        extra = ["-pluralonly"] if locale == "en" else []
        subprocess.run([tool("lupdate"), "-locations", "none", "-no-obsolete", *extra,
                        "-target-language", locale, *SOURCES, "-ts", str(path)],
                       cwd=ROOT, check=True, capture_output=True)


def lrelease(ts: dict[str, pathlib.Path] = TS, out_dir: pathlib.Path = QM_DIR) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    for locale, path in ts.items():
        subprocess.run([tool("lrelease"), "-silent", str(path), "-qm",
                        str(out_dir / f"wheeltec_assistant_{locale}.qm")], check=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--release", action="store_true", help="compile the .qm files only")
    args = ap.parse_args()
    if args.release:
        lrelease()
    else:
        lupdate()
    return 0


if __name__ == "__main__":
    sys.exit(main())
