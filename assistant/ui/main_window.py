"""The main window: a page per port (ui/port_page.py: its port bar, traffic pane, send pane,
plots, path, modes and its side dock's drive panel, readout and badges, over one
``PortConnection``), the menus and the status bar.

One port is the window as it always was.  File → Open another port… adds a connection tab per
port above the pages (hidden while there is one); the tab chosen is the port the window shows
and the keyboard drives (its tab title marked, the status bar says "Driving: PORT"), and only
a click on a tab changes it.  STOP, Space and Esc stop every port; closing the window zeroes
every port; a port lost is said on its own tab while the others run on.

Data moves one way: each link's inbox is drained into its session on the window's display
clock, and the visible views sample the session on the same clock (ui/display_clock.py: one
timer for all of them, their turns on one grid).  Nothing here reads per frame, and nothing
here touches pyserial.
"""
from __future__ import annotations

import re

from PySide6.QtCore import QByteArray, QSettings, Qt, Slot
from PySide6.QtGui import QAction, QActionGroup, QCloseEvent, QKeySequence, QShortcut
from PySide6.QtWidgets import (QDockWidget, QHBoxLayout, QLabel, QMainWindow, QMenu,
                               QMessageBox, QStackedWidget, QTabBar, QToolButton, QVBoxLayout,
                               QWidget)

from .. import __version__
from ..link import LinkState
from ..session import Session
from ..session.outgoing import Outgoing, StopCause
from .boundary import qt_override
from .baud_offer import BaudOffer
from .connection import PortConnection
from .display_clock import DisplayClock
from .elided import ElidingStatusBar
from .hotplug import PortWatcher
from .port_page import MODES_TAB, PATH_TAB, PLOTS_TAB, PortPage
from .retranslating import Retranslating
from .steady import make_steady, set_steady_text
from .session_menu import SessionMenu
from .text_log_controls import TextLogControls
from .translation import Translations

__all__ = ["MODES_TAB", "PATH_TAB", "PLOTS_TAB", "MainWindow"]

FIRST_SIZE = (1280, 720)  # the window's size at its first start: a 1366×768 laptop holds it
TITLE_BAR_ALLOWANCE = 48  # px of a screen's height the window manager's frame may take
# the status bar and link quality: about twice a second is plenty to read (600 ms: on the
# pane's fast pace, 300 ms, every other turn; 500 ms made wake-ups of its own)
STATUS_MS = 600
DRIVEN_MARK = "▶ "  # before the driven port's tab title (the tab bar is shown from 2 ports)


class MainWindow(Retranslating, QMainWindow):
    def __init__(self, settings: QSettings | None = None, *,
                 watcher: PortWatcher | None = None, lang: str = "en",
                 translations: Translations | None = None) -> None:
        super().__init__()
        self.translations = translations
        self.setObjectName("mainWindow")
        self.settings = settings if settings is not None else QSettings()
        self.lang = lang
        # One timer for every live view of the window (the first port's drain first).
        self.clock = DisplayClock(self)
        self._owns_watcher = watcher is None
        self.watcher = watcher if watcher is not None else PortWatcher(self)
        self.pages: list[PortPage] = []
        self._current = 0  # the page shown and driven
        self._shut = False

        # The connection tabs over the pages, shown once a second port is opened: the tab
        # chosen is the port shown and driven.
        self.connection_tabs = QTabBar(objectName="connectionTabs", expanding=False,
                                       tabsClosable=True)
        self.connection_tabs.setStyleSheet("QTabBar::tab:selected { font-weight: bold; }")
        self.add_port_button = QToolButton(objectName="addPortButton", text="+",
                                           autoRaise=True)
        self.add_port_button.clicked.connect(lambda: self.add_port())
        self.tab_row = QWidget(objectName="connectionRow")
        row = QHBoxLayout(self.tab_row)
        row.setContentsMargins(0, 0, 0, 0)
        row.addWidget(self.connection_tabs)
        row.addWidget(self.add_port_button)
        row.addStretch(1)
        self.tab_row.hide()
        self.stack = QStackedWidget(objectName="portPages")
        central = QWidget(self)
        layout = QVBoxLayout(central)
        layout.setContentsMargins(6, 6, 6, 6)
        layout.addWidget(self.tab_row)
        layout.addWidget(self.stack, 1)
        self.setCentralWidget(central)

        # The dock beside every tab shows the driven page's STOP, drive panel, readout,
        # badges and link quality (a port's at a time: a panel hidden is a panel disarmed).
        self.dock_stack = QStackedWidget(objectName="dockPages")
        self.drive_dock = QDockWidget(self, objectName="driveDock")
        self.drive_dock.setWidget(self.dock_stack)
        self.drive_dock.setFeatures(QDockWidget.DockWidgetFeature.DockWidgetMovable
                                    | QDockWidget.DockWidgetFeature.DockWidgetFloatable)
        self.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, self.drive_dock)

        # messages cut in the middle to the room the counters leave (ui/elided.py)
        self.setStatusBar(ElidingStatusBar(self))
        self.driving_label = QLabel(objectName="status_driving")
        self.driving_label.setStyleSheet("font-weight: bold;")
        self.statusBar().addPermanentWidget(self.driving_label)
        self.driving_label.hide()  # one port: nothing to choose
        self._status_labels = {k: QLabel(objectName=f"status_{k}") for k in
                               ("rate", "bytes", "bad", "stray", "age", "sent")}
        for label in self._status_labels.values():
            # Room for the longest text up front, and a fixed size, so the bar is not laid
            # out at every tick (see ui/steady.py).
            make_steady(label, "0" * 14)
            self.statusBar().addPermanentWidget(label)

        # STOP, Space and Esc stop every port: the window's shortcuts (the panels' own would
        # be ambiguous with two), an armed panel's key filter calls the same stop_all.
        self._stop_shortcuts = []
        for key in (Qt.Key.Key_Space, Qt.Key.Key_Escape):
            shortcut = QShortcut(QKeySequence(key), self)
            shortcut.setContext(Qt.ShortcutContext.WindowShortcut)
            shortcut.activated.connect(lambda: self.stop_all(StopCause.STOP))
            self._stop_shortcuts.append(shortcut)

        self._add_page()
        self._build_menus()
        self.baud_offer = BaudOffer(self)  # bytes but no frame: offer the baud finder

        self._status_view = self.clock.add("status", self.update_status, STATUS_MS / 1000)
        self._status_view.start()
        self.connection_tabs.currentChanged.connect(self._on_connection_tab)
        self.connection_tabs.tabCloseRequested.connect(self.close_page)

        self._restore()
        self.sessions.restore_last()  # the last session used, as it was at the last close
        self.set_language(lang)  # the panes' field labels, and the catalogs if not yet in
        self.retranslate()
        self.update_status()
        if self._owns_watcher:
            self.watcher.start()

    # -- the pages, one per port -------------------------------------------------------------

    def _add_page(self) -> PortPage:
        page = PortPage(self, self.watcher, name=str(len(self.pages)) if self.pages else "")
        self.pages.append(page)
        self.stack.addWidget(page)
        self.dock_stack.addWidget(page.dock_body)
        index = self.connection_tabs.addTab("")
        if index == 0:  # the first port's tab stays: the sessions are its
            for side in (QTabBar.ButtonPosition.RightSide, QTabBar.ButtonPosition.LeftSide):
                self.connection_tabs.setTabButton(0, side, None)
        page.title_changed.connect(self._show_titles)
        page.link_status.connect(lambda _s, p=page: self._on_page_status(p))
        scratch = QMenu(page)  # its capture actions, moved into File while it is driven
        page.capture.add_to_menu(scratch)
        # File → Log to text file…: each port's pane has its own log (two never share a file)
        page.text_log = TextLogControls(
            page, peers=lambda: [p.text_log for p in self.pages if hasattr(p, "text_log")])
        page.connection.drained.append(page.text_log.follow)
        page.link_status.connect(page.text_log.link_status)
        page.text_log.retranslate()
        page.text_log.add_to_menu(scratch)
        page.file_actions = scratch.actions()
        return page

    def add_port(self, url: str | None = None) -> PortPage:
        """File → Open another port… (or +): a page of its own with its own port bar; shown
        and driven from now on (the person asked for it).  ``url``: the port bar names it
        (the person still opens it)."""
        page = self._add_page()
        page.restore(self.settings)
        if url:
            page.port_bar.select_url(url)
        page.set_language(self.lang)
        page.retranslate()
        self.tab_row.show()
        self.driving_label.show()
        self.select_page(len(self.pages) - 1)
        page.port_bar.port_combo.setFocus()  # the port picker: choose or type, then Open
        typed = page.port_bar.port_combo.lineEdit()
        if typed is not None:  # what is typed replaces the port offered, not runs into it
            typed.selectAll()
        return page

    def open_capture_streams(self, page: PortPage, path: str, streams: list) -> bool:
        """A capture of several ports opened on ``page``: it replays the first stream, a page
        per other stream replays that one (each named by its port and model; a page with no
        port open is taken first, then pages are added), and one transport, any page's,
        plays, pauses, seeks them all on one clock."""
        idle = [p for p in self.pages if p is not page and not p.port_name()]
        others = idle[:len(streams) - 1]
        pages = [page] + others + [self.add_port() for _ in streams[1 + len(others):]]
        speed = page.capture.transport_bar.speed_combo.currentIndex()
        for p in pages[1:]:  # every stream at the speed the first page shows
            p.capture.interactive = page.capture.interactive
            p.capture.transport_bar.speed_combo.setCurrentIndex(speed)
        opened = []
        for p, stream in zip(pages, streams):
            if p.capture.open_capture(path, stream=stream.id):
                opened.append(p.capture)
        for c in opened:
            c.join_replay(opened)
        self.select_page(self.pages.index(page))
        return bool(opened) and opened[0] is page.capture

    @Slot(int)
    def close_page(self, index: int) -> None:
        """Close a port's tab: zero first (its link sends zero as it closes), its threads
        joined, its views off the clock.  The first port's tab stays (close its port with
        the port bar's Close)."""
        if index <= 0 or index >= len(self.pages):
            return
        page = self.pages.pop(index)
        for other in self.pages:
            if other.connection.core.primary is page.connection.core:
                other.connection.core.pair(None)
        page.connection.core.pair(None)
        page.shutdown(StopCause.PORT_CLOSED)
        page.text_log.shutdown()  # its last lines written and "log stopped"
        blocked = self.connection_tabs.blockSignals(True)
        self.connection_tabs.removeTab(index)
        self.connection_tabs.blockSignals(blocked)
        self.stack.removeWidget(page)
        self.dock_stack.removeWidget(page.dock_body)
        page.dock_body.deleteLater()
        page.deleteLater()
        if len(self.pages) == 1:
            self.tab_row.hide()
            self.driving_label.hide()
        self.select_page(min(self._current if self._current < index else self._current - 1,
                             len(self.pages) - 1), force=True)

    def select_page(self, index: int, force: bool = False) -> None:
        """Show and drive page ``index`` (a click on its tab: the one way it changes).  The
        page left goes out of sight, its drive panel with it: that stops what its keys drove
        and disarms it (what its panes stream goes on, and Space still stops it)."""
        if not 0 <= index < len(self.pages) or (index == self._current and not force):
            return
        old = self.page if self._current < len(self.pages) else None
        if old is not None and old is not self.pages[index]:
            self._menu_actions(old, False)
        self._current = index
        page = self.pages[index]
        blocked = self.connection_tabs.blockSignals(True)
        self.connection_tabs.setCurrentIndex(index)
        self.connection_tabs.blockSignals(blocked)
        self.stack.setCurrentWidget(page)
        self.dock_stack.setCurrentWidget(page.dock_body)
        if hasattr(self, "file_menu"):
            self._menu_actions(page, True)
            self._fill_pair_menu()
        page.connection.schedule_drain()  # the pane shows what came while it was hidden
        self._show_titles()
        self.update_status()

    @Slot(int)
    def _on_connection_tab(self, index: int) -> None:
        self.select_page(index)

    def _menu_actions(self, page: PortPage, on: bool) -> None:
        """The driven page's capture actions are File's first (their shortcuts with them)."""
        for action in page.file_actions:
            self.file_menu.removeAction(action)
        if on:
            self.file_menu.insertActions(self.sessions.menu.menuAction(), page.file_actions)
            page.capture.update_actions()  # (what it offers depends on how many ports)

    @property
    def page(self) -> PortPage:
        """The page shown and driven."""
        return self.pages[self._current]

    @property
    def text_log(self) -> TextLogControls:
        """The driven page's text log (File → Log to text file… acts on it)."""
        return self.page.text_log

    @property
    def connections(self) -> list[PortConnection]:
        return [page.connection for page in self.pages]

    def notice_prefix(self, page: PortPage) -> str:
        """'PORT: ' before what a port says in the status bar, when there are several."""
        if len(self.pages) < 2:
            return ""
        return (page.port_name() or self.tr("No port")) + ": "

    def port_tag(self, page: PortPage) -> str:
        """What a port's capture files are named after when there are several ports ('' with
        one: the names as they always were): its name, safe in a file name."""
        if len(self.pages) < 2:
            return ""
        name = page.port_name() or page.port_bar.current_url() or str(self.pages.index(page))
        return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_.")

    @Slot()
    def _show_titles(self) -> None:
        tabs = self.connection_tabs
        for i, page in enumerate(self.pages):
            text = page.title()
            if i == self._current:
                text = DRIVEN_MARK + text
            if tabs.tabText(i) != text:
                tabs.setTabText(i, text)
            lost = page.link_state in (LinkState.LOST, LinkState.RECONNECTING)
            tabs.setTabTextColor(i, Qt.GlobalColor.red if lost else self.palette().windowText()
                                 .color())
            tabs.setTabToolTip(i, page.controller.status.url
                               if page.controller.status is not None else "")
            close = tabs.tabButton(i, QTabBar.ButtonPosition.RightSide)
            if close is not None:  # (Qt's own 'Close Tab' is not in our catalogue)
                close.setToolTip(self.tr("Close this port (zero is sent first)"))
        name = self.page.port_name() or self.tr("No port")
        self.driving_label.setText(self.tr("Driving: %1").replace("%1", name))

    def _on_page_status(self, page: PortPage) -> None:
        if page is self.page:
            self.update_status()

    # -- the window's names for the driven page (the one page of a one-port window) --------

    @property
    def connection(self) -> PortConnection:
        """The driven connection: the port the window shows and the keyboard drives."""
        return self.page.connection

    @property
    def session(self) -> Session:
        return self.page.session

    @property
    def controller(self):
        """The driven connection's LinkController."""
        return self.page.controller

    @property
    def outgoing(self) -> Outgoing:
        return self.page.outgoing

    port_bar = property(lambda self: self.page.port_bar)
    receive_pane = property(lambda self: self.page.receive_pane)
    send_pane = property(lambda self: self.page.send_pane)
    splitter = property(lambda self: self.page.splitter)
    tabs = property(lambda self: self.page.tabs)
    capture = property(lambda self: self.page.capture)
    drive_panel = property(lambda self: self.page.drive_panel)
    readout = property(lambda self: self.page.readout)
    health = property(lambda self: self.page.health)
    link_quality = property(lambda self: self.page.link_quality)
    dock_body = property(lambda self: self.page.dock_body)
    plots = property(lambda self: self.page.plots)
    odometry_view = property(lambda self: self.page.odometry_view)
    modes_panel = property(lambda self: self.page.modes_panel)
    _plots = property(lambda self: self.page._plots)
    _odometry_view = property(lambda self: self.page._odometry_view)
    _modes_panel = property(lambda self: self.page._modes_panel)
    _verify_dialog = property(lambda self: self.page._verify_dialog)
    verify_evidence = property(lambda self: self.page.verify_evidence)

    def open_port(self, settings, reconnect: bool = True) -> None:
        self.page.open_port(settings, reconnect)

    def close_port(self) -> None:
        self.page.close_port()

    def drain(self) -> None:
        """Move what the driven port's link reported into its session (ui/connection.py)."""
        self.page.drain()

    def set_verifying(self, evidence) -> None:
        self.page.set_verifying(evidence)

    # -- one Stop for every port -----------------------------------------------------------

    def stop_all(self, cause: StopCause = StopCause.STOP) -> None:
        """STOP, Space, Esc: every port's senders end and zero goes last on each wire (the
        driven port's first: the one a person watches)."""
        pages = [self.page] + [p for p in self.pages if p is not self.page]
        if cause is StopCause.STOP:
            # Zero on every wire first, before any port's panes are told (their work is
            # ~3 ms a port here, and the fourth port's zero waited for the other three's);
            # each port's full stop below ends its senders and puts zero last again.
            for page in pages:
                page.controller.stop_motion(resend=True, mode=0)
        errors = []
        for page in pages:
            try:
                page.drive_panel.stop_everything(cause)
            except Exception as e:  # noqa: BLE001 - one port's failure must not spare the rest
                errors.append(e)
        if errors:
            raise errors[0]

    # -- two ports of one board -------------------------------------------------------------

    def _fill_pair_menu(self) -> None:
        """File → Second port of: the driven port marked as another tab's chassis's second
        port (USART1 beside USART3): its 0x7C frames show with that chassis."""
        menu = self.pair_menu
        menu.clear()
        page = self.page
        core = page.connection.core
        group = QActionGroup(menu)
        none = QAction(self.tr("No other port"), menu, checkable=True,
                       checked=core.primary is None)
        none.triggered.connect(lambda: self.pair(page, None))
        group.addAction(none)
        menu.addAction(none)
        for other in self.pages:
            if other is page or other.connection.core.primary is not None:
                continue
            action = QAction(other.title(), menu, checkable=True,
                             checked=core.primary is other.connection.core)
            action.triggered.connect(lambda _=False, o=other: self.pair(page, o))
            group.addAction(action)
            menu.addAction(action)
        menu.menuAction().setVisible(len(self.pages) > 1)  # one port: File as it always was

    def pair(self, page: PortPage, primary: PortPage | None) -> None:
        """``page``'s port is ``primary``'s chassis's second port (None: its own chassis)."""
        page.connection.core.pair(None if primary is None else primary.connection.core)
        self._fill_pair_menu()

    # -- menus and text --------------------------------------------------------------------

    def _build_menus(self) -> None:
        self.file_menu = self.menuBar().addMenu("")
        self.file_menu.aboutToShow.connect(self._fill_pair_menu)
        self.sessions = SessionMenu(self)  # File → Sessions (session/profiles.py)
        self.sessions.add_to_menu(self.file_menu)
        self.file_menu.addSeparator()
        self.add_port_action = QAction(self, objectName="addPortAction",
                                       shortcut=QKeySequence("Ctrl+Shift+O"))
        self.add_port_action.triggered.connect(lambda: self.add_port())
        self.file_menu.addAction(self.add_port_action)
        self.pair_menu = self.file_menu.addMenu("")
        self.pair_menu.setObjectName("pairMenu")
        self.file_menu.addSeparator()
        self.quit_action = QAction(self, shortcut=QKeySequence.StandardKey.Quit)
        self.quit_action.triggered.connect(self.close)
        self.file_menu.addAction(self.quit_action)
        self._menu_actions(self.page, True)
        self.view_menu = self.menuBar().addMenu("")
        self.language_menu = self.view_menu.addMenu("")
        group = QActionGroup(self)
        self.language_actions = {}
        for code, name in (("en", "English"), ("zh", "中文")):
            action = QAction(name, self, checkable=True, checked=code == self.lang)
            action.triggered.connect(lambda _=False, c=code: self.set_language(c))
            group.addAction(action)
            self.language_menu.addAction(action)
            self.language_actions[code] = action
        self.tools_menu = self.menuBar().addMenu("")
        self.verify_action = QAction(self, objectName="verifyAction")
        self.verify_action.triggered.connect(self.open_verify)
        self.tools_menu.addAction(self.verify_action)
        self.help_menu = self.menuBar().addMenu("")
        self.about_action = QAction(self)
        self.about_action.triggered.connect(self._about)
        self.doctor_action = QAction(self, objectName="doctorAction")  # the port doctor
        self.doctor_action.triggered.connect(self.open_doctor)
        self.help_menu.addAction(self.doctor_action)
        self.help_menu.addAction(self.about_action)
        self._fill_pair_menu()

    def retranslate(self) -> None:
        self.setWindowTitle(self.tr("WHEELTEC Serial Assistant"))
        self.drive_dock.setWindowTitle(self.tr("Drive"))
        self.file_menu.setTitle(self.tr("&File"))
        self.quit_action.setText(self.tr("&Quit"))
        self.add_port_action.setText(self.tr("Open &another port…"))
        self.add_port_action.setToolTip(self.tr(
            "Open another port beside this one, in a tab of its own; STOP, Space and Esc stop "
            "every port"))
        self.add_port_button.setToolTip(self.add_port_action.toolTip())
        self.pair_menu.setTitle(self.tr("Second &port of"))
        self.pair_menu.setToolTip(self.tr(
            "This port is another tab's chassis's second port (USART1 beside USART3): its "
            "0x7C frames show with that chassis"))
        self.view_menu.setTitle(self.tr("&View"))
        self.language_menu.setTitle(self.tr("&Language"))
        self.tools_menu.setTitle(self.tr("&Tools"))
        self.verify_action.setText(self.tr("&Verify chassis…"))
        self.help_menu.setTitle(self.tr("&Help"))
        self.about_action.setText(self.tr("&About"))
        self.doctor_action.setText(self.tr("Why is there no &port?"))
        for page in self.pages:
            page.retranslate()
            page.text_log.retranslate()
        self.sessions.retranslate()
        self._fill_pair_menu()
        if hasattr(self, "_status_view"):
            self.update_status()

    def set_language(self, lang: str) -> None:
        """Switch the window's language live: Qt's catalogs (every widget re-reads its texts
        on the LanguageChange that follows) and the field tables' labels and explanations."""
        if self.translations is not None:
            self.translations.install(lang)
        self.lang = lang
        for page in self.pages:
            page.set_language(lang)
        action = self.language_actions.get(lang)
        if action is not None:
            action.setChecked(True)
        self.settings.setValue("ui/language", lang)

    def _about(self) -> None:
        QMessageBox.about(self, self.tr("About"), self.tr(
            "<b>WHEELTEC Serial Assistant</b> {version}<br>Decodes, drives and plots WHEELTEC "
            "robot chassis over their serial port.").format(version=__version__))

    # -- the status bar (the driven port's) --------------------------------------------------

    def _set_status_text(self, key: str, text: str, style: str = "") -> None:
        label = self._status_labels[key]
        set_steady_text(label, text)
        if label.styleSheet() != style:
            label.setStyleSheet(style)

    def update_status(self) -> None:
        page = self.page
        s = page.session.stats.snapshot()
        page.drive_panel.set_flag_stop(page.session.flag_stop)
        page.check_model()
        put = self._set_status_text
        # A closed or lost port has no rate, and the age of its last frame is no warning.
        status = page.controller.status
        live = status is not None and status.state == LinkState.OPEN
        put("rate", self.tr("%1 frames/s").replace("%1", f"{s.frames_per_s:.0f}"
                                                    if live else "–"))
        put("bytes", self.tr("%1 B/s").replace("%1", f"{s.bytes_per_s:.0f}" if live else "–"))
        put("bad", self.tr("bad BCC: %1").replace("%1", str(s.bad_checksum)),
            "color: #c62828;" if s.bad_checksum else "")
        put("stray", self.tr("stray: %1 B").replace("%1", str(s.stray_bytes)))
        if s.last_frame_age_s is None:
            age = self.tr("no frame yet")
        else:
            age = self.tr("last frame %1 s ago").replace("%1", f"{s.last_frame_age_s:.1f}")
        stale = live and s.last_frame_age_s is not None and s.last_frame_age_s > 1.0
        put("age", age, "color: #b35900;" if stale else "")
        put("sent", self.tr("sent: %1").replace("%1", str(s.writes)))
        if page.link_quality.body.isVisibleTo(self):  # shown (or about to be) and not folded
            page.link_quality.show_stats(s, live)
        self.baud_offer.observe(s, live)

    # -- the guided check (Tools → Verify chassis…) ---------------------------------------

    @Slot()
    def open_verify(self) -> None:
        """Show the driven port's guided check; it (and assistant.verify) is built the first
        time (one per port: a run on each port at once, one at a time on a port)."""
        self.page.open_verify()

    def open_doctor(self) -> None:
        """Help → Why is there no port?: the port doctor's report (ui/doctor_dialog.py)."""
        from .doctor_dialog import show_doctor
        show_doctor(self)

    # -- settings and closing --------------------------------------------------------------

    def _restore(self) -> None:
        s = self.settings
        geometry = s.value("window/geometry")
        if isinstance(geometry, QByteArray) and not geometry.isEmpty():
            self.restoreGeometry(geometry)
        else:
            # The first start: 1280×720, or the screen's room less a title bar if smaller.
            room = self.screen().availableGeometry()
            self.resize(min(FIRST_SIZE[0], room.width()),
                        min(FIRST_SIZE[1], room.height() - TITLE_BAR_ALLOWANCE))
        dock_state = s.value("window/state")
        if isinstance(dock_state, QByteArray):
            self.restoreState(dock_state)
        self.pages[0].restore(s)

    def save_settings(self) -> None:
        s = self.settings
        s.setValue("window/geometry", self.saveGeometry())
        s.setValue("window/state", self.saveState())
        s.setValue("ui/language", self.lang)
        self.pages[0].save(s)  # the first port's set-up is the one the next start opens with
        self.sessions.save_on_close()
        s.sync()

    def shutdown(self) -> None:
        """Zero on every wire, threads joined, settings saved.  Safe to call twice."""
        errors = []
        # zero on every port first (a guided check ended, its thread joined), then each
        # link closed (it sends zero as it closes)
        for page in self.pages:
            try:
                page.stop_sending(StopCause.WINDOW_CLOSED)
            except Exception as e:  # noqa: BLE001 - every port is zeroed, whatever one does
                errors.append(e)
        for page in self.pages:
            try:
                page.shutdown()
            except Exception as e:  # noqa: BLE001
                errors.append(e)
        for page in self.pages:
            page.text_log.shutdown()
        if self._owns_watcher:
            self.watcher.stop()
        self.clock.stop()
        if errors:
            raise errors[0]

    @qt_override(degrade=lambda self, event: self.shutdown())
    def closeEvent(self, event: QCloseEvent) -> None:
        try:
            self.save_settings()
        finally:
            self.shutdown()  # zero on the wire, whatever saving the settings did
        super().closeEvent(event)
