"""The hex log view: one line per frame, bad frame, stray run, sent write or gap, each field
in its colour, in a scroll area that paints only what is new.

Why not a QListView or QTableView: every row insertion makes an item view repaint its whole
viewport (and QListView's cost grows with the row count), while this view scrolls the pixels
already on screen and paints only the rows that appeared.  Rows are laid out once (cached
QTextLayouts), so a refresh costs about what its new rows cost.
"""
from __future__ import annotations

from collections import OrderedDict

from PySide6.QtCore import QEvent, QPoint, QPointF, QRect, Qt, Signal
from PySide6.QtGui import (QColor, QFont, QFontMetricsF, QGlyphRun, QImage, QKeySequence,
                           QPainter, QPixmap, QRawFont, QTextCharFormat, QTextLayout)
from PySide6.QtWidgets import QAbstractScrollArea, QToolButton, QToolTip, QWidget

from ..protocol.annotate import (DEFAULT_SUMMARY, clock_text, line_summary, printable,
                                  summary_width)
from ..protocol.fields import FrameSpec
from ..session import BAD, FRAME, GAP, SENT, STRAY, LogEntry
from ..session.text_log import STRAY_ROW_BYTES  # long stray runs wrap, xxd-like (as the text log)
from . import palette
from .boundary import qt_override, report_failure
from .retranslating import Retranslating

VIEW_ROWS = 5_000  # the view's scrollback (capture to a file for long sessions)
LAYOUT_CACHE = 400  # laid-out rows kept: a few screens' worth


class Row:
    """One painted line that is a slice of a long stray run (a whole line is its LogEntry,
    which has the same ``entry``, ``lo``, ``hi`` and ``data``).  Not changed once made."""

    __slots__ = ("entry", "lo", "hi")

    def __init__(self, entry: LogEntry, lo: int, hi: int) -> None:
        self.entry = entry
        self.lo = lo
        self.hi = hi

    def __repr__(self) -> str:
        return f"Row(seq={self.entry.seq}, lo={self.lo}, hi={self.hi})"

    @property
    def data(self) -> bytes:
        return self.entry.data[self.lo:self.hi]


_RUNS: dict[tuple[str, int], list[tuple[int, int, str]]] = {}


def _field_runs(spec: FrameSpec, length: int) -> list[tuple[int, int, str]]:
    """(first byte, last byte + 1, colour) for each field that fits ``length`` bytes."""
    key = (spec.name, length)
    runs = _RUNS.get(key)
    if runs is None:
        runs = _RUNS[key] = [(f.offset, min(f.offset + f.size, length),
                              palette.field_color_name(f))
                             for f in spec.fields if f.offset < length]
    return runs


def _field_at(spec: FrameSpec, index: int):
    for f in spec.fields:
        if index in f.span:
            return f
    return None


def _summary(entry: LogEntry, groups: frozenset[str] = DEFAULT_SUMMARY) -> str:
    """The values worth reading without selecting the line: those of the chosen groups."""
    return "" if entry.spec is None else line_summary(entry.spec, entry.data, groups)


def row_text(row: Row, with_time: bool = True, groups: frozenset[str] = DEFAULT_SUMMARY) -> str:
    """The line as plain text (copy, accessibility).  ``decode`` reads such lines back: the
    byte pairs after the tag, up to the two spaces before the reading."""
    e = row.entry
    stamp = clock_text(e.t) + " " if with_time else ""
    hexes = " ".join(f"{b:02X}" for b in row.data)
    if e.kind == FRAME:
        return f"{stamp}RX {hexes}  {_summary(e, groups)}".rstrip()
    if e.kind == BAD:
        return (f"{stamp}RX {hexes}  ✗ BCC 0x{e.actual:02X}, expected 0x{e.expected:02X}"
                if e.actual >= 0 else f"{stamp}RX {hexes}  ✗ bad frame")
    if e.kind == STRAY:
        return f"{stamp}?? {hexes}  |{printable(row.data)}|"
    if e.kind == SENT:
        return f"{stamp}TX {hexes}  {_summary(e, groups)}".rstrip()
    return f"{stamp}-- link lost for {e.note} s --"


class _ColourFormats(dict):
    """A text format per colour, made on first use."""

    def __missing__(self, colour: str) -> QTextCharFormat:
        fmt = QTextCharFormat()
        fmt.setForeground(QColor(colour))
        self[colour] = fmt
        return fmt


class _ColourPens(dict):
    def __missing__(self, colour: str) -> QColor:
        c = self[colour] = QColor(colour)
        return c


class CellText:
    """Text in a fixed-pitch font drawn as a run of glyphs at arithmetic positions, never
    shaped: drawText shapes its string anew at every call, and the two of a frame's row (the
    stamp and the reading) were most of the row's cost (~125 us of ~250 here).  A text with
    a character the font lacks (which drawText would take from a fallback font) is left to
    drawText: ``draw`` returns False."""

    def __init__(self, font: QFont, cw: float) -> None:
        self.raw = QRawFont.fromFont(font)
        self.cw = cw
        # A run per length, its cells' positions set once: handing a run its positions cost
        # as much again as its glyphs (~10 us for a reading's worth).
        self._runs: dict[int, QGlyphRun] = {}

    def draw(self, painter: QPainter, x: float, baseline: float, text: str) -> bool:
        if not text or not self.raw.isValid():
            return not text
        indexes = self.raw.glyphIndexesForString(text)
        if 0 in indexes:
            return False
        run = self._runs.get(len(text))
        if run is None:
            run = self._runs[len(text)] = QGlyphRun()
            run.setRawFont(self.raw)
            run.setPositions([QPointF(self.cw * i, 0.0) for i in range(len(text))])
        run.setGlyphIndexes(indexes)
        painter.drawGlyphRun(QPointF(x, baseline), run)
        return True


class RowPainter:
    """Paints one row: time, direction tag, coloured hex, then a short reading.  Every
    character is one cell wide, so a byte's position is arithmetic (hover, selection)."""

    def __init__(self, font: QFont) -> None:
        self.font = font
        # Float metrics: an integer advance drifts by a pixel every few characters.
        self.metrics = QFontMetricsF(font)
        self.cw = self.metrics.horizontalAdvance("0")
        self.cells = CellText(font, self.cw)
        self.show_time = True
        self.summary_groups = DEFAULT_SUMMARY  # what a line's reading shows
        self.lang = "en"
        self.tr_bad = "✗ BCC 0x{actual:02X}, expected 0x{expected:02X}"
        self.tr_gap = "link lost for {seconds} s"
        self._cache: OrderedDict[tuple, QTextLayout] = OrderedDict()
        self._formats: dict[str, QTextCharFormat] = _ColourFormats()
        # colour -> byte value -> its two hex digits: at most 256 values x the field colours
        self._glyphs: dict[str, dict[int, QPixmap]] = {}
        self._glyph_dpr = 1.0
        self._frame_columns: dict[str, tuple] = {}  # frame type -> _columns()
        self._pens = _ColourPens()
        self._widths: dict[tuple, int] = {}  # see width()
        self.row_width = self.width_of_chars(150)  # the widest row so far: the view keeps it
        self._painter: QPainter | None = None  # the painter begin() was last called with
        self._right = float("inf")  # what lies right of this x (device) is not painted
        self._sheets_left = 1

    @property
    def row_height(self) -> int:
        return int(self.metrics.height()) + 2

    def width_of_chars(self, n: int) -> int:
        return int(4 + self.cw * n) + 8

    def width(self, row: Row) -> int:
        """How wide the row can paint, in pixels (an upper bound for a frame, whose reading
        is as wide as its widest values), so that scrolling sideways reaches its end.  Rows
        that would paint as wide share a key: a dictionary look-up per row."""
        e = row.entry
        key = (e.kind, e.spec and e.spec.name, row.hi - row.lo, len(e.note))
        w = self._widths.get(key)
        if w is None:
            if e.spec is not None and e.kind in (FRAME, SENT) and len(e.data) == e.spec.length:
                w = self.width_of_chars((13 if self.show_time else 0) + 3 + 3 * len(e.data) + 1
                                        + summary_width(e.spec, self.summary_groups))
            else:  # rare lines, maybe in Chinese: measured
                w = int(4 + self.metrics.horizontalAdvance(
                    "".join(t for t, _ in self.runs(row)))) + 8
            self._widths[key] = w
        return w

    def hex_x(self) -> float:
        """Where the first hex digit starts, from the row's left edge."""
        return 4 + self.cw * ((13 if self.show_time else 0) + 3)

    def byte_at(self, row: Row, x: float) -> int | None:
        """Index (into the entry's data) of the byte under x, or None."""
        rel = x - self.hex_x()
        if rel < 0:
            return None
        i, within = divmod(rel, 3 * self.cw)
        i = int(i)
        if within >= 2 * self.cw or i >= row.hi - row.lo:
            return None
        return row.lo + i

    def runs(self, row: Row) -> list[tuple[str, str]]:
        """The row as (text, colour) runs, left to right; every character one cell wide."""
        e = row.entry
        out = []
        if self.show_time:
            out.append((clock_text(e.t) + " ", palette.TIME))
        if e.kind == GAP:
            out.append(("-- " + self.tr_gap.format(seconds=e.note) + " --", palette.GAP))
            return out
        tag = {FRAME: "RX ", BAD: "RX ", STRAY: "?? ", SENT: "TX "}[e.kind]
        out.append((tag, palette.SENT if e.kind == SENT else palette.TIME))
        data = row.data
        if e.spec is not None and e.kind in (FRAME, BAD, SENT):
            bcc_at = e.spec.bcc_index
            hexes = data.hex(" ").upper() + " "
            for lo, hi, colour in _field_runs(e.spec, len(data)):
                out.append((hexes[3 * lo:3 * hi],
                            palette.BAD if e.kind == BAD and lo == bcc_at else colour))
            if e.kind == BAD:
                out.append((" " + (self.tr_bad.format(actual=e.actual, expected=e.expected)
                                   if e.actual >= 0 else "✗"), palette.BAD))
            else:
                out.append((" " + _summary(e, self.summary_groups), palette.DEFAULT))
        else:
            colour = palette.SENT if e.kind == SENT else palette.STRAY
            pad = 3 * max(0, STRAY_ROW_BYTES - len(data)) if e.kind == STRAY else 1
            out.append((data.hex(" ").upper() + " " * (1 + pad), colour))
            out.append(("|" + printable(data) + "|", palette.STRAY_TEXT))
        return out

    def _layout(self, row: Row) -> QTextLayout:
        """A laid-out line, cached: a row scrolls through many refreshes before it leaves the
        view, and laying it out once is what keeps a refresh cheap."""
        key = (row.entry.seq, row.lo, self.show_time, self.lang, self.tr_bad,
               self.summary_groups)
        layout = self._cache.get(key)
        if layout is not None:
            self._cache.move_to_end(key)
            return layout
        runs = self.runs(row)
        text = "".join(t for t, _ in runs)
        formats = []
        at = 0
        for chunk, colour in runs:
            fr = QTextLayout.FormatRange()
            fr.start, fr.length = at, len(chunk)
            fr.format = self._formats[colour]
            formats.append(fr)
            at += len(chunk)
        layout = QTextLayout(text, self.font)
        layout.setFormats(formats)
        layout.setCacheEnabled(True)
        layout.beginLayout()
        line = layout.createLine()
        line.setLineWidth(1e6)
        line.setPosition(QPointF(0, 0))
        layout.endLayout()
        self._cache[key] = layout
        if len(self._cache) > LAYOUT_CACHE:
            self._cache.popitem(last=False)
        return layout

    def begin(self, painter: QPainter, right: float | None = None) -> None:
        """Before a paint's rows: the painter's screen (glyphs are drawn again for another),
        and ``right``, the x past which nothing is in sight (the paint's area): a frame's
        reading is cut there.  In a 1280-px window the pane shows about a third of a frame's
        reading, and drawing the rest cost as much as the whole row's hex."""
        self._painter = painter
        self._right = float("inf") if right is None else right
        self._sheets_left = 1  # colours whose 256 glyphs this paint may make (see _glyph)
        dpr = painter.device().devicePixelRatioF()
        if dpr != self._glyph_dpr:  # another screen: the glyphs are drawn again for it
            self._glyph_dpr = dpr
            for glyphs in self._glyphs.values():
                glyphs.clear()

    def paint(self, painter: QPainter, row: Row, rect: QRect, selected: bool,
              highlight: QColor, highlighted_text: QColor) -> None:
        if selected:
            painter.fillRect(rect, highlight)
            painter.save()
            painter.setFont(self.font)
            painter.setPen(highlighted_text)
            painter.drawText(QPointF(rect.x() + 4, rect.y() + 1 + self.metrics.ascent()),
                             "".join(t for t, _ in self.runs(row)))
            painter.restore()
            return
        background = _BACKGROUND.get(row.entry.kind)
        if background is not None:
            painter.fillRect(rect, background)
        e = row.entry
        if e.kind == FRAME and e.spec is not None and len(e.data) == e.spec.length:
            self._paint_frame(painter, row, rect)
        else:
            self._layout(row).draw(painter, QPointF(rect.x() + 4, rect.y() + 1))

    def _paint_frame(self, painter: QPainter, row: Row, rect: QRect) -> None:
        """A good frame, the most common row by far: its bytes are drawn from pre-rendered
        glyphs (one pixmap per byte value and colour) and the rest as two plain texts, which
        costs a fraction of laying the line out with a format per field.  At 100 frames/s
        this is most of what the window does, hence the tables made once per frame type."""
        if painter is not self._painter:
            self.begin(painter)  # (a caller that paints rows of its own)
        e = row.entry
        x = rect.x() + 4.0
        top = rect.y() + 1
        base = top + self.metrics.ascent()
        painter.setFont(self.font)
        painter.setPen(self._pens[palette.TIME])
        cells = self.cells
        # the stamp and the tag share a colour: one text
        text = clock_text(e.t) + " RX" if self.show_time else "RX"
        if not cells.draw(painter, x, base, text):
            painter.drawText(QPointF(x, base), text)
        draw = painter.drawPixmap
        left = int(self.hex_x() + rect.x())
        data = e.data
        right = self._right
        for dx, colour, glyphs, b in zip(*self._columns(e.spec), data):
            if left + dx > right:
                break  # out of sight, and so is the rest
            glyph = glyphs.get(b)
            draw(left + dx, top, glyph if glyph is not None else self._glyph(colour, b))
        summary_x = rect.x() + self.hex_x() + self.cw * (3 * len(data) + 1)
        if summary_x > right:
            return
        painter.setPen(self._pens[palette.DEFAULT])
        text = _summary(e, self.summary_groups)
        if right < summary_x + self.cw * len(text):
            # the characters up to the edge of sight (and two more, for a glyph's overhang)
            text = text[:int((right - summary_x) / self.cw) + 2]
        if not cells.draw(painter, summary_x, base, text):
            painter.drawText(QPointF(summary_x, base), text)

    def _columns(self, spec: FrameSpec) -> tuple[list[int], list[str], list[dict[int, QPixmap]]]:
        """Per byte of a frame: its x offset from the first hex digit (whole pixels, so the
        glyphs stay crisp), its field's colour and that colour's glyphs."""
        cols = self._frame_columns.get(spec.name)
        if cols is None or cols[3] is not spec:
            offsets, colours = [], []
            for lo, hi, colour in _field_runs(spec, spec.length):
                for i in range(lo, hi):
                    offsets.append(round(3 * self.cw * i))
                    colours.append(colour)
            tables = [self._glyphs.setdefault(c, {}) for c in colours]
            cols = self._frame_columns[spec.name] = (offsets, colours, tables, spec)
        return cols[0], cols[1], cols[2]

    def _glyph(self, colour: str, value: int) -> QPixmap:
        """A byte's two hex digits in one colour.  The first time a colour is asked for, all
        256 are rendered, side by side on one image by one painter, and cut out: a painter
        of its own for each glyph cost ~130 us a glyph in the running window, and the glyphs
        a noisy stream needs were still being made a minute on (0.3 % of a core).  A paint
        makes one colour's 256 (3-5 ms) and the other glyphs it needs one at a time: the
        first frame has eight colours, and all of them at once made its paint a 76 ms stall."""
        dpr = self._glyph_dpr
        w, h = 2 * self.cw + 1, self.row_height
        gw, gh = int(w * dpr + 1), int(h * dpr + 1)
        if self._sheets_left <= 0:
            glyph = QPixmap(gw, gh)
            glyph.setDevicePixelRatio(dpr)
            glyph.fill(Qt.GlobalColor.transparent)
            p = QPainter(glyph)
            try:
                p.setFont(self.font)
                p.setPen(QColor(colour))
                p.drawText(QPointF(0, self.metrics.ascent()), f"{value:02X}")
            finally:
                p.end()
            self._glyphs[colour][value] = glyph
            return glyph
        self._sheets_left -= 1
        sheet = QImage(gw * 256, gh, QImage.Format.Format_ARGB32_Premultiplied)
        sheet.setDevicePixelRatio(dpr)
        sheet.fill(Qt.GlobalColor.transparent)
        p = QPainter(sheet)
        try:
            p.setFont(self.font)
            p.setPen(QColor(colour))
            # Each at a whole pixel, as if drawn on a pixmap of its own; all 512 digits in
            # one glyph run (256 drawText calls made the first paint a 100 ms stall).
            raw = self.cells.raw
            digits = raw.glyphIndexesForString("0123456789ABCDEF") if raw.isValid() else [0]
            if 0 in digits:
                for v in range(256):  # (a font without them: the fallback font's digits)
                    p.drawText(QPointF(v * gw / dpr, self.metrics.ascent()), f"{v:02X}")
            else:
                run = QGlyphRun()
                run.setRawFont(raw)
                run.setGlyphIndexes([digits[v >> i & 15] for v in range(256) for i in (4, 0)])
                run.setPositions([QPointF(v * gw / dpr + i * self.cw, 0.0)
                                  for v in range(256) for i in (0, 1)])
                p.drawGlyphRun(QPointF(0, self.metrics.ascent()), run)
        finally:
            p.end()
        glyphs = self._glyphs[colour]
        for v in range(256):
            glyph = QPixmap.fromImage(sheet.copy(v * gw, 0, gw, gh))
            glyph.setDevicePixelRatio(dpr)
            glyphs[v] = glyph
        return glyphs[value]

    def invalidate(self) -> None:
        self._cache.clear()
        self._widths.clear()


_BACKGROUND = {SENT: QColor("#eef4fc"), BAD: QColor("#fdecec"), GAP: QColor("#fdecec")}




class HexLogView(Retranslating, QAbstractScrollArea):
    """Capped rows, painted by a RowPainter; rows are selected by click, Shift/Ctrl-click,
    the arrow keys and Ctrl+A.  ``current_changed(row)`` says which row has the cursor.

    Following: while ``following``, the newest row is on screen.  Scrolling away from the
    bottom (wheel, scroll bar, keys) stops following and ``follow_changed(False)`` says so; a
    button over the rows counts the lines that came since and jumps back, as do End and
    scrolling back to the bottom."""
    current_changed = Signal(int)
    copy_requested = Signal()
    follow_changed = Signal(bool)

    def __init__(self, font: QFont, capacity: int = VIEW_ROWS, parent: QWidget | None = None):
        super().__init__(parent)
        self.painter = RowPainter(font)
        self.capacity = capacity
        self.rows: list[Row] = []
        self._current: int | None = None
        self._anchor: int | None = None
        self._selected: set[tuple[int, int]] = set()  # (seq, lo): survives rows dropping out
        self.hover_text = lambda pos: ""  # the pane supplies the words
        self.following = True
        self._left_by_scrolling = False  # (then reaching the bottom again follows again)
        self._unseen = 0  # rows appended since following stopped
        self._moving = 0  # > 0 while the view itself moves the scroll bar
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        # Always there: a scroll bar that comes and goes moves the rows sideways, and a user
        # looking for it on a fresh start did not find it.
        self.setVerticalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOn)
        self.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAsNeeded)
        self.viewport().setAutoFillBackground(True)
        self.viewport().setMouseTracking(True)
        self.verticalScrollBar().setSingleStep(1)
        self.verticalScrollBar().valueChanged.connect(self._on_scrolled)
        self.horizontalScrollBar().setSingleStep(int(self.painter.cw * 4))
        # Over the rows, not in the viewport (whose pixels scroll): shown while not following.
        self.jump_button = QToolButton(self, objectName="jumpToNewestButton")
        self.jump_button.setCursor(Qt.CursorShape.PointingHandCursor)
        self.jump_button.setStyleSheet(
            "QToolButton { background: #1565c0; color: white; border: none; "
            "border-radius: 11px; padding: 3px 12px; font-weight: bold; }"
            "QToolButton:hover { background: #0d47a1; }")
        self.jump_button.clicked.connect(self.jump_to_newest)
        self.jump_button.hide()
        self._update_scrollbars()
        self.retranslate()

    def retranslate(self) -> None:
        self.jump_button.setToolTip(self.tr("Show the newest line and follow again (End)"))
        self._show_jump_button()

    # -- following -------------------------------------------------------------------------

    def set_following(self, on: bool) -> None:
        """Follow the newest line (and show it now), or stay where the view is."""
        changed = on != self.following
        self.following = on
        self._left_by_scrolling = False
        if on:
            self._unseen = 0
            self.scroll_to_bottom()
        self._show_jump_button()
        if changed:
            self.follow_changed.emit(on)

    def jump_to_newest(self) -> None:
        self.set_following(True)

    @property
    def unseen(self) -> int:
        """Lines that came since following stopped."""
        return self._unseen

    def _on_scrolled(self, value: int) -> None:
        if self._moving:
            return
        at_bottom = value >= self.verticalScrollBar().maximum()
        if self.following and not at_bottom:
            self.following, self._left_by_scrolling, self._unseen = False, True, 0
            self._show_jump_button()
            self.follow_changed.emit(False)
        elif not self.following and at_bottom and self._left_by_scrolling:
            self.set_following(True)

    def _show_jump_button(self) -> None:
        b = self.jump_button
        if self.following:
            b.hide()
            return
        text = (self.tr("↓ %n new line(s)", "", self._unseen) if self._unseen
                else self.tr("↓ Newest line"))
        if b.text() != text:
            b.setText(text)
            b.adjustSize()
        self._place_jump_button()
        b.show()
        b.raise_()

    def _place_jump_button(self) -> None:
        b, area = self.jump_button, self.viewport().geometry()
        b.move(area.right() - b.width() - 16, area.bottom() - b.height() - 10)

    # -- rows ------------------------------------------------------------------------------

    def append(self, entries: list[LogEntry]) -> None:
        # A flood's pull is 5000 entries: a whole line is its own row (no object made for it),
        # and one row of each kind of line is measured (a frame type's full lines all paint
        # as wide), not every row.
        measure = {(e.kind, id(e.spec), len(e.data), len(e.note)): e for e in entries}
        if any(k[0] == STRAY and k[2] > STRAY_ROW_BYTES for k in measure):
            rows: list = []
            for e in entries:  # long stray runs wrap: a Row a piece
                n = len(e.data)
                if e.kind == STRAY and n > STRAY_ROW_BYTES:
                    rows += [Row(e, i, min(i + STRAY_ROW_BYTES, n))
                             for i in range(0, n, STRAY_ROW_BYTES)]
                else:
                    rows.append(e)
            measure = {(r.entry.kind, id(r.entry.spec), r.hi - r.lo, len(r.entry.note)): r
                       for r in rows}
        else:
            rows = entries
        if not rows:
            return
        bar = self.verticalScrollBar()
        top = bar.value()
        width = self.painter.width
        widest = max(map(width, measure.values()))
        if widest > self.painter.row_width:
            self.painter.row_width = widest  # (the scroll bars are set below)
        self.rows.extend(rows)
        dropped = max(0, len(self.rows) - self.capacity)
        if dropped:
            del self.rows[:dropped]
            for name in ("_current", "_anchor"):
                value = getattr(self, name)
                if value is not None:
                    setattr(self, name, value - dropped if value >= dropped else None)
        if self.following:
            bar.blockSignals(True)  # the pixels are moved below, once
            self._update_scrollbars()
            bar.setValue(bar.maximum())
            bar.blockSignals(False)
            shift = bar.value() - (top - dropped)
            if 0 < shift < self._visible_rows():
                viewport, h = self.viewport(), self.painter.row_height
                viewport.scroll(0, -shift * h)
                # The viewport is seldom a whole number of rows: the blank strip below the
                # last whole row moved up with the pixels, over the top of the first new row,
                # where the scroll's own exposed strip does not reach.  Paint the new rows whole.
                top = (self._visible_rows() - shift) * h
                viewport.update(QRect(0, top, viewport.width(), viewport.height() - top))
            else:
                self.viewport().update()
        else:
            bar.blockSignals(True)
            self._update_scrollbars()
            bar.setValue(max(0, top - dropped))  # the same rows stay in view
            bar.blockSignals(False)
            if dropped or len(self.rows) - len(rows) < top + self._visible_rows():
                self.viewport().update()
            self._unseen += len(rows)
            self._show_jump_button()

    def clear(self) -> None:
        self.rows.clear()
        self._current = self._anchor = None
        self._selected.clear()
        self.painter.row_width = self.painter.width_of_chars(150)
        self._update_scrollbars()
        self.set_following(True)
        self.viewport().update()

    def invalidate(self) -> None:
        """Forget cached layouts (language, timestamps or the reading's fields changed), measure
        the rows again and repaint."""
        self.painter.invalidate()
        width = self.painter.width
        self.painter.row_width = max([self.painter.width_of_chars(150)]
                                     + [width(r) for r in self.rows])
        self._update_scrollbars()
        self.viewport().update()

    # -- geometry --------------------------------------------------------------------------

    def _visible_rows(self) -> int:
        return max(1, self.viewport().height() // self.painter.row_height)

    def _update_scrollbars(self) -> None:
        v = self.verticalScrollBar()
        page = self._visible_rows()
        self._moving += 1  # a new range is not the user scrolling
        try:
            v.setRange(0, max(0, len(self.rows) - page))
            v.setPageStep(page)
            h = self.horizontalScrollBar()
            h.setRange(0, max(0, self.painter.row_width - self.viewport().width()))
            h.setPageStep(self.viewport().width())
            if self.following:
                v.setValue(v.maximum())
        finally:
            self._moving -= 1

    @qt_override()
    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        self._update_scrollbars()  # (following: the newest row stays on screen)
        if self.jump_button.isVisible():
            self._place_jump_button()

    @qt_override(lambda self, dx, dy: self.viewport().update())
    def scrollContentsBy(self, dx: int, dy: int) -> None:
        self.viewport().scroll(dx, dy * self.painter.row_height)

    def row_at(self, pos: QPoint) -> int | None:
        """The row under a viewport position."""
        i = self.verticalScrollBar().value() + pos.y() // self.painter.row_height
        return i if 0 <= i < len(self.rows) else None

    def row_rect(self, i: int) -> QRect:
        """A row's rectangle in viewport coordinates (it may lie outside the viewport)."""
        h = self.painter.row_height
        y = (i - self.verticalScrollBar().value()) * h
        return QRect(-self.horizontalScrollBar().value(), y, self.painter.row_width, h)

    def byte_at(self, pos: QPoint) -> tuple[int, int] | None:
        """(row, byte index into the row's entry) under a viewport position."""
        i = self.row_at(pos)
        if i is None:
            return None
        b = self.painter.byte_at(self.rows[i], pos.x() + self.horizontalScrollBar().value())
        return None if b is None else (i, b)

    def scroll_to_bottom(self) -> None:
        bar = self.verticalScrollBar()
        self._moving += 1
        try:
            bar.setValue(bar.maximum())
        finally:
            self._moving -= 1

    # -- painting --------------------------------------------------------------------------

    @qt_override()
    def paintEvent(self, event) -> None:
        p = QPainter(self.viewport())
        try:
            h = self.painter.row_height
            first = self.verticalScrollBar().value()
            area = event.rect()
            lo = first + area.top() // h
            hi = min(len(self.rows), first + area.bottom() // h + 1)
            pal = self.palette()
            highlight, highlighted = pal.highlight().color(), pal.highlightedText().color()
            self.painter.begin(p, area.right())
            for i in range(lo, hi):
                row = self.rows[i]
                rect = self.row_rect(i)
                try:
                    selected = (row.entry.seq, row.lo) in self._selected
                    self.painter.paint(p, row, rect, selected, highlight, highlighted)
                except Exception as error:
                    # One line that cannot be drawn must not take the view (or the window)
                    # with it: it says so in place and the log has the traceback.
                    report_failure("HexLogView.paintEvent (a line)", error)
                    self._paint_unreadable(p, rect)
        finally:
            p.end()

    def _paint_unreadable(self, p: QPainter, rect: QRect) -> None:
        p.resetTransform()
        p.setClipping(False)
        p.fillRect(rect, _BACKGROUND[BAD])
        p.setPen(QColor(palette.BAD))
        p.setFont(self.painter.font)
        p.drawText(QPointF(rect.x() + 4, rect.y() + 1 + self.painter.metrics.ascent()),
                   self.tr("⚠ this line could not be drawn (the log file has the details)"))

    # -- selection -------------------------------------------------------------------------

    def current(self) -> int | None:
        return self._current

    def set_current(self, i: int, extend: bool = False, toggle: bool = False) -> None:
        if not 0 <= i < len(self.rows):
            return
        if extend and self._anchor is not None:
            lo, hi = sorted((self._anchor, i))
            self._selected = {(r.entry.seq, r.lo) for r in self.rows[lo:hi + 1]}
        elif toggle:
            key = (self.rows[i].entry.seq, self.rows[i].lo)
            self._selected ^= {key}
            self._anchor = i
        else:
            self._selected = {(self.rows[i].entry.seq, self.rows[i].lo)}
            self._anchor = i
        self._current = i
        self._ensure_visible(i)
        self.viewport().update()
        self.current_changed.emit(i)

    def select_all(self) -> None:
        self._selected = {(r.entry.seq, r.lo) for r in self.rows}
        self.viewport().update()

    def selected_rows(self) -> list[Row]:
        return [r for r in self.rows if (r.entry.seq, r.lo) in self._selected]

    def _ensure_visible(self, i: int) -> None:
        bar = self.verticalScrollBar()
        if i < bar.value():
            bar.setValue(i)
        elif i >= bar.value() + self._visible_rows():
            bar.setValue(i - self._visible_rows() + 1)

    @qt_override()
    def mousePressEvent(self, event) -> None:
        if event.button() == Qt.MouseButton.LeftButton:
            i = self.row_at(event.position().toPoint())
            if i is not None:
                mods = event.modifiers()
                self.set_current(i, extend=bool(mods & Qt.KeyboardModifier.ShiftModifier),
                                 toggle=bool(mods & Qt.KeyboardModifier.ControlModifier))
        super().mousePressEvent(event)

    @qt_override()
    def keyPressEvent(self, event) -> None:
        if event.matches(QKeySequence.StandardKey.SelectAll):
            self.select_all()
            return
        if event.matches(QKeySequence.StandardKey.Copy):
            self.copy_requested.emit()
            return
        if event.key() == Qt.Key.Key_End:
            self.jump_to_newest()
            return
        if event.key() == Qt.Key.Key_Home:
            self.verticalScrollBar().setValue(0)  # (which stops following)
            return
        step = {Qt.Key.Key_Up: -1, Qt.Key.Key_Down: 1,
                Qt.Key.Key_PageUp: -self._visible_rows(),
                Qt.Key.Key_PageDown: self._visible_rows()}.get(event.key())
        if step is not None and self.rows:
            start = self._current if self._current is not None else len(self.rows) - 1
            target = max(0, min(len(self.rows) - 1, start + step))
            self.set_current(target,
                             extend=bool(event.modifiers() & Qt.KeyboardModifier.ShiftModifier))
            return
        super().keyPressEvent(event)

    @qt_override(lambda self, event: QAbstractScrollArea.viewportEvent(self, event))
    def viewportEvent(self, event) -> bool:
        if event.type() == QEvent.Type.ToolTip:
            text = self.hover_text(event.pos())
            if text:
                QToolTip.showText(event.globalPos(), text, self.viewport())
            else:
                QToolTip.hideText()
            return True
        return super().viewportEvent(event)
