"""The fonts folder for Qt's offscreen platform in the Wine check (check.sh runs this with the
Windows Python once, with fontTools from the check's wheels).

On Windows the offscreen platform reads fonts with FreeType from one folder (QT_QPA_FONTDIR):
no fontconfig and no Windows font API behind it.  That reader skips .ttc collections (the
Chinese font is one), and nothing resolves the family "monospace" it names as the fixed font
(fontconfig does on Linux; the native Windows platform names Consolas instead), so the hex
pane would be drawn in a proportional font.  Hence: the first face of each collection as a
.ttf, and a copy of the monospaced font under the family name "monospace".

    python fonts.py OUT_DIR MONOSPACED_FONT FONT...
"""
import os
import shutil
import sys

from fontTools.ttLib import TTCollection, TTFont

FAMILY_NAME_IDS = (1, 4, 16)  # family, full name, typographic family


def main() -> int:
    out, mono, fonts = sys.argv[1], sys.argv[2], sys.argv[3:]
    os.makedirs(out, exist_ok=True)
    for path in [mono, *fonts]:
        name = os.path.splitext(os.path.basename(path))[0]
        if path.lower().endswith(".ttc"):
            TTCollection(path).fonts[0].save(os.path.join(out, name + ".ttf"))
        else:
            shutil.copy(path, out)
    font = TTFont(mono)
    table = font["name"]
    for record in list(table.names):
        if record.nameID in FAMILY_NAME_IDS:
            table.setName("monospace", record.nameID, record.platformID, record.platEncID,
                          record.langID)
    font.save(os.path.join(out, "monospace.ttf"))
    print("fonts in", out, sorted(os.listdir(out)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
