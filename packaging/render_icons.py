"""Render the application icon: the SVG drawn by hand becomes the PNGs the package ships
(window icon, desktop icon) and the multi-size .ico the Windows build embeds in its .exe.

Run it after changing ``assistant/resources/icons/wheeltec-assistant.svg`` and commit what it
writes:

    QT_QPA_PLATFORM=offscreen python packaging/render_icons.py

Only Qt is needed (PySide6-Essentials carries QtSvg); the .ico is written here by hand because
Qt's ico writer stores one image per file and Pillow is not a dependency.
"""
from __future__ import annotations

import pathlib
import struct
import sys

from PySide6.QtCore import QBuffer, QByteArray, QIODevice, Qt
from PySide6.QtGui import QGuiApplication, QImage, QPainter
from PySide6.QtSvg import QSvgRenderer

ROOT = pathlib.Path(__file__).resolve().parent.parent
ICONS = ROOT / "assistant" / "resources" / "icons"
SVG = ICONS / "wheeltec-assistant.svg"
ICO = ROOT / "packaging" / "wheeltec-assistant.ico"
SIZES = (16, 32, 48, 128, 256)


def render(renderer: QSvgRenderer, size: int) -> QImage:
    image = QImage(size, size, QImage.Format.Format_ARGB32_Premultiplied)
    image.fill(Qt.GlobalColor.transparent)
    painter = QPainter(image)
    painter.setRenderHint(QPainter.RenderHint.Antialiasing)
    renderer.render(painter)
    painter.end()
    return image.convertToFormat(QImage.Format.Format_ARGB32)


def png_bytes(image: QImage) -> bytes:
    data = QByteArray()
    buffer = QBuffer(data)
    buffer.open(QIODevice.OpenModeFlag.WriteOnly)
    if not image.save(buffer, "PNG"):
        raise RuntimeError("Qt could not encode a PNG")
    return bytes(data)


def ico_bytes(pngs: dict[int, bytes]) -> bytes:
    """An ICO file whose entries are PNG images (read by Windows Vista and later)."""
    header = struct.pack("<HHH", 0, 1, len(pngs))
    entries, blobs = b"", b""
    offset = len(header) + 16 * len(pngs)
    for size, blob in sorted(pngs.items()):
        side = 0 if size >= 256 else size  # 0 means 256 in an ICONDIRENTRY
        entries += struct.pack("<BBBBHHII", side, side, 0, 0, 1, 32, len(blob), offset + len(blobs))
        blobs += blob
    return header + entries + blobs


def main() -> int:
    app = QGuiApplication.instance() or QGuiApplication(sys.argv[:1])  # noqa: F841 (fonts, paint)
    renderer = QSvgRenderer(str(SVG))
    if not renderer.isValid():
        print(f"cannot read {SVG}", file=sys.stderr)
        return 1
    pngs = {}
    for size in SIZES:
        pngs[size] = png_bytes(render(renderer, size))
        path = ICONS / f"wheeltec-assistant-{size}.png"
        path.write_bytes(pngs[size])
        print(f"wrote {path.relative_to(ROOT)}")
    ICO.write_bytes(ico_bytes(pngs))
    print(f"wrote {ICO.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
