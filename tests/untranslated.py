"""What a Chinese window must not show: English words.  Used by the translation tests to walk
a window (every widget, menu, dialog, table cell, tooltip and plot label a user can see) and
list each visible text that still has English in it.

"English" is decided per word: a run of ASCII letters (and digits, _ - /) with at least two
letters in a row that is not on ``ALLOWED``: units, protocol and product names, field names
that are deliberately the same in both languages, key names.  Hex bytes, numbers, file names
and port paths are taken out before the words are read.
"""
from __future__ import annotations

import re

# Words that stay as they are in a Chinese window: units, protocol and product names, hex,
# field names that are deliberately both (vx, flag_stop ...), and what the user typed.
ALLOWED_ASCII = re.compile(
    r"^(?:[0-9A-F]{2}(?: [0-9A-F]{2})*|[\d.,:+\-–%×/ ]+|WHEELTEC|BCC|DTR|RTS|CTS|ROS|PNG|UTF-8|"
    r"GBK|UTF|LF|CR|CRLF|USB|VID|PID|ID|IMU|REP-103|Hz|ms|min|m/s|mm/s|rad/s|mrad/s|m/s²|V|A|B|"
    r"B/s|s|mm|m|mV|LSB|sim|kB|MB|GB|"
    r"diff|akm|mec|omni|4wd|vx|vy|vz|ax|ay|az|gx|gy|gz|flag_stop|battery|mode|flag|x|y|z|θ|"
    r"X|Y|Z|W|S|A|D|Q|E|Esc|Enter|Ctrl|Shift|Space|N|\u2014|\u2026)$")
# Proper names and formats a Chinese user reads as they are.
NAMES = {"CuteCom", "Linux", "Windows", "macOS", "Wine", "Python", "PySide6", "Qt", "STM32",
         "C50X", "C50C", "C63A", "S100", "S200", "S300", "CH340", "CH341", "CP2102", "CP210x",
         "FTDI", "PL2303", "brltty", "udev", "dialout", "uucp", "sudo", "usermod", "ModemManager",
         "JSON", "HTML", "CSV", "MCAP", "PCAP", "pcap", "mcap", "csv", "json", "html",
         "mecanum", "omni", "Ackermann", "BCC", "TX", "RX", "COM", "LPT", "tty", "ttyUSB", "ttyACM",
         "ttyS", "pty", "OK", "FAIL", "PASS", "dmesg", "lsusb", "pip", "Mbit", "kbit", "bit",
         "RATE_xx_HZ", "RATE_20_HZ", "Ctrl", "PgUp", "PgDn", "Home", "End", "Tab", "Backspace",
         "Del", "Ins", "Alt", "Meta", "Up", "Down", "Left", "Right", "Return", "mAh", "mA", "dB",
         "Ctrl-Z", "SIGTSTP", "WASD", "QE", "ASCII", "Unicode", "hex", "HEX", "CRC", "MCU", "LED",
         "ID", "RGB", "KB", "Mbps", "bps", "sudo", "cdc_acm", "ch341", "cp210x", "ftdi_sio",
         "pl2303", "usbserial", "serial", "getty", "stty", "lsof", "fuser", "WSL", "usbipd",
         "Xmodem", "Ymodem", "Zmodem", "dpkg", "apt", "dnf", "pacman", "TTL", "UART", "RS232",
         "RS485", "GND", "TXD", "RXD", "VCC", "DSR", "DCD", "RI", "DB9", "NMEA", "URL", "IP",
         "English", "STOP", "SHA-256", "verify", "doctor", "pandas", "PlotJuggler", "Foxglove",
         "Wireshark", "watchdog", "XON", "XOFF"}


def _field_names() -> set[str]:
    """The field tables' names (vx, charge_current, distance1 ...): the hex log's summaries
    and the CSV columns use them in both languages, as the command line does."""
    from assistant.protocol.fields import ALL_SPECS, COMMAND_VARIANTS
    return {f.name for spec in (*ALL_SPECS, *COMMAND_VARIANTS) for f in spec.fields}


NAMES |= _field_names()
# A path, a file name, a URL or a port: the user's or the system's words, not ours.
PATHLIKE = re.compile(
    r"(?<![\w.])(?:[A-Za-z]:\\|\\\\|/|~/)[^\s'\"<>()，。：；、]*"  # /dev/ttyUSB0, C:\\...
    r"|[\w.-]+\.(?:json|html|csv|mcap|pcap|wtcap|hex|bin|txt|log|ini|qm|ts|py|conf|rules)\b"
    r"|\b(?:sim|file|socket|rfc2217|loop|spy|hwgrep|alt)://\S*|\bCOM\d+\b"
    r"|\b[0-9a-fA-F]{4}:[0-9a-fA-F]{4}\b|\b0x[0-9A-Fa-f]+\b"  # USB ids, hex
    r"|\bv?\d+(?:\.\d+)+\w*\b|\b\d+[A-Za-z]+\b|\b[A-Z]+\d+[A-Za-z]*\b"  # 1.2.3, 6S, CH340
    r"|\b(?:send|monitor|decode|verify|doctor|sim|capture|export|replay)\s+--[a-z-]+"  # ours
    r"|(?<![\w-])--?[a-z][a-z-]*"  # a command-line option: --boot
    r"|\b[a-z]+(?:\.[a-z_]+)+\b"  # a check's id: link.rate, motion.vz.sign
    r"|\bRATE_[\w/]+"  # the firmware's rate settings
    r"|(?<![\w.])\.[a-z]{2,4}\b"  # a file's extension: .hex
    r"|`[^`]*`")  # a command to type, quoted


def english_words(text: str) -> list[str]:
    """The English words left in ``text`` (HTML tags and entities, paths, hex and numbers
    with their units taken out first)."""
    plain = re.sub(r"</?[A-Za-z][^<>]*>", " ", text)  # tags, not "< 20 or > 25.5 V"
    plain = re.sub(r"&[a-z]+;|&#\d+;", " ", plain).replace("&", "")
    plain = PATHLIKE.sub(" ", plain)
    words = re.findall(r"[A-Za-z0-9][A-Za-z0-9_]*(?:[-/][A-Za-z0-9²]+)*", plain)
    # vx/vy/vz is three allowed words; frames/s is not (but m/s is allowed as a whole)
    words = [part for w in words for part in ([w] if ALLOWED_ASCII.match(w) else w.split("/"))]
    return [w for w in words if re.search("[A-Za-z]{2}", w) and not ALLOWED_ASCII.match(w)
            and w not in NAMES]


def model_texts(view):
    """Every cell's display text and tooltip, and the headers', of an item view's model
    (the top level and one level of children: the tables and trees the window has)."""
    from PySide6.QtCore import QModelIndex, Qt
    model = view.model()
    if model is None:
        return
    roles = (Qt.ItemDataRole.DisplayRole, Qt.ItemDataRole.ToolTipRole)
    for orientation, count in ((Qt.Orientation.Horizontal, model.columnCount()),
                               (Qt.Orientation.Vertical, model.rowCount())):
        for i in range(count):
            for role in roles:
                value = model.headerData(i, orientation, role)
                if isinstance(value, str):
                    yield value

    def cells(parent, depth):
        for r in range(model.rowCount(parent)):
            for c in range(model.columnCount(parent)):
                index = model.index(r, c, parent)
                for role in roles:
                    value = model.data(index, role)
                    if isinstance(value, str):
                        yield value
                if depth < 1 and c == 0 and model.rowCount(index) > 0:
                    yield from cells(index, depth + 1)
    yield from cells(QModelIndex(), 0)


def submenus(root) -> dict:
    """Every menu under ``root`` by the action that opens it (QMenu.menuAction()).  Not
    QAction.menu(): PySide6 6.9's binding of it hands the menu to Python, which deletes it
    once the wrapper is let go (seen with 6.9.3, the version the Windows check pins: every
    menu of the menu bar was gone after one walk; 6.12 keeps them)."""
    from PySide6.QtWidgets import QMenu
    return {menu.menuAction(): menu for menu in root.findChildren(QMenu)}


def menu_texts(menu, where: str, opens: dict | None = None):
    """A menu's title and, for every action in it and its submenus: text, tooltip, status tip.
    ``opens``: submenus() of a widget holding them all (by default the menu's own)."""
    opens = submenus(menu) if opens is None else opens
    yield where, menu.title()
    for action in menu.actions():
        if action.isSeparator():
            continue
        name = f"{where} › {action.text() or action.objectName()}"
        for text in (action.text(), action.toolTip(), action.statusTip(), action.whatsThis(),
                     action.iconText()):
            yield name, text
        if action in opens:
            yield from menu_texts(opens[action], name, opens)


def widget_texts(root):
    """(where, text) for every text a user can see in ``root`` as it stands: each widget shown
    (to the root), its tooltip and status tip, labels, buttons, group titles, combo items,
    placeholders, read-only text, tables and trees, tabs, progress texts, dock titles, the
    actions it carries (context menus, tool buttons' menus) and pyqtgraph's plot labels."""
    from PySide6.QtWidgets import (QAbstractButton, QAbstractItemView, QComboBox, QDockWidget,
                                   QGroupBox, QLabel, QLineEdit, QMainWindow, QPlainTextEdit,
                                   QProgressBar, QTabBar, QTextEdit, QWidget)
    widgets = [root, *root.findChildren(QWidget)]
    for w in widgets:
        if w is not root and (not w.isVisibleTo(root) or w.window() is not root):
            continue  # hidden, or in a window of its own (a dialog is walked by itself)
        where = f"{type(w).__name__}#{w.objectName() or '?'}"
        if w.isWindow():
            yield where, w.windowTitle()
        yield where + " tooltip", w.toolTip()
        yield where + " status tip", w.statusTip()
        yield where + " what's this", w.whatsThis()
        if isinstance(w, QLabel):
            yield where, w.text()
        elif isinstance(w, QAbstractButton):
            yield where, w.text()
            menu = getattr(w, "menu", lambda: None)()
            if menu is not None:
                yield from menu_texts(menu, where + " menu")
        elif isinstance(w, QGroupBox):
            yield where, w.title()
        elif isinstance(w, QComboBox):
            if not w.isEditable():  # an editable one holds what the user typed (ports, history)
                for i in range(w.count()):
                    yield where, w.itemText(i)
                    tip = w.itemData(i, 3)  # Qt.ToolTipRole
                    if isinstance(tip, str):
                        yield where + " item tooltip", tip
            elif w.lineEdit() is not None:
                yield where + " placeholder", w.lineEdit().placeholderText()
        elif isinstance(w, QLineEdit):
            yield where + " placeholder", w.placeholderText()
        elif isinstance(w, (QPlainTextEdit, QTextEdit)):
            yield where + " placeholder", w.placeholderText()
            if w.isReadOnly():  # what the program wrote there (the doctor's report ...)
                yield where, w.toPlainText()
        elif isinstance(w, QAbstractItemView):
            for text in model_texts(w):
                yield where, text
        elif isinstance(w, QTabBar):
            for i in range(w.count()):
                yield where, w.tabText(i)
                yield where + " tab tooltip", w.tabToolTip(i)
        elif isinstance(w, QProgressBar):
            if w.isTextVisible():
                yield where, w.text()
        elif isinstance(w, QDockWidget):
            yield where, w.windowTitle()
        if isinstance(w, QMainWindow):
            yield where + " status", w.statusBar().currentMessage()
            opens = submenus(w.menuBar())
            for action in w.menuBar().actions():
                if action in opens:
                    yield from menu_texts(opens[action], "menu", opens)
        if hasattr(w, "rows") and hasattr(getattr(w, "painter", None), "runs"):
            for row in w.rows[-200:]:  # the hex log's painted lines (ui/hex_log.py)
                yield where + " line", "".join(text for text, _ in w.painter.runs(row))
        for action in w.actions():  # context menus and shortcuts with a text
            if not action.isSeparator():
                yield where + " action", action.text()
                yield where + " action tooltip", action.toolTip()
    yield from _plot_texts(root)


def _plot_texts(root):
    """pyqtgraph's headers and axis labels are painted items, not widgets."""
    try:
        import pyqtgraph as pg
    except ImportError:  # pragma: no cover
        return
    for view in root.findChildren(pg.GraphicsView):
        if not view.isVisibleTo(root):
            continue
        for item in view.scene().items():
            if isinstance(item, pg.LabelItem) and item.isVisible():
                yield "plot label", item.text
            elif isinstance(item, pg.AxisItem) and item.isVisible() and item.label.isVisible():
                yield "plot axis", item.labelText + " " + (item.labelUnits or "")
            elif isinstance(item, pg.TextItem) and item.isVisible():
                yield "plot text", item.toPlainText()


def leftovers(pairs) -> list[tuple[str, str]]:
    """The (where, text) pairs whose text still has English words in it, each once."""
    seen, out = set(), []
    for where, text in pairs:
        if text and english_words(text) and (where, text) not in seen:
            seen.add((where, text))
            out.append((where, text))
    return out
