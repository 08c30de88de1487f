"""The main window: the port bar on top, the receive pane, the send pane, the status bar.

It holds the port's connection (ui/connection.py: the link controller, the session, the
outgoing rules, the drain's pace; ``connections`` is the list, ``connection`` the current one)
and moves data one way: the link's inbox is drained into the session on the window's display
clock, and the views sample the session on the same clock (ui/display_clock.py: one timer for
all of them, their turns on one grid).  Nothing here reads per frame, and nothing here touches
pyserial.
"""
from __future__ import annotations

import gc

from PySide6.QtCore import QByteArray, QCoreApplication, QSettings, Qt, Slot
from PySide6.QtGui import QAction, QActionGroup, QCloseEvent, QKeySequence
from PySide6.QtWidgets import (QDockWidget, QLabel, QMainWindow, QMessageBox, QSplitter,
                               QTabWidget, QVBoxLayout, QWidget)

from .. import __version__
from ..chassis_models import model_from_url
from ..link import LineSettings, LinkState, LinkStatus
from ..messages import as_text
from ..session import Session
from ..session.outgoing import Outgoing, StopCause
from .boundary import qt_override
from .baud_offer import BaudOffer
from .capture_controls import CaptureControls
from .connection import PortConnection
from .display_clock import DisplayClock
from .drive_panel import DrivePanel
from .elided import ElidingStatusBar
from .health_badges import HealthBadges
from .hotplug import PortWatcher
from .link_quality import LinkQuality
from .port_bar import PortBar
from .readout import LiveReadout
from .receive_pane import ReceivePane
from .retranslating import Retranslating
from .steady import make_steady, set_steady_text
from .send_pane import SendPane
from .session_menu import SessionMenu
from .text_log_controls import TextLogControls
from .side_dock import DockBody
from .translation import Translations

PLOTS_TAB, PATH_TAB, MODES_TAB = 1, 2, 3  # the tabs after Traffic, built when first shown
FIRST_SIZE = (1280, 720)  # the window's size at its first start: a 1366×768 laptop holds it
TITLE_BAR_ALLOWANCE = 48  # px of a screen's height the window manager's frame may take
# the status bar and link quality: about twice a second is plenty to read (600 ms: on the
# pane's fast pace, 300 ms, every other turn; 500 ms made wake-ups of its own)
STATUS_MS = 600


class MainWindow(Retranslating, QMainWindow):
    def __init__(self, settings: QSettings | None = None, *,
                 watcher: PortWatcher | None = None, lang: str = "en",
                 translations: Translations | None = None) -> None:
        super().__init__()
        self.translations = translations
        self.setObjectName("mainWindow")
        self.settings = settings if settings is not None else QSettings()
        self.lang = lang
        # One timer for every live view of the window (the drain first: it is added first).
        self.clock = DisplayClock(self)
        # One connection per port (one today): its link, session, outgoing rules and drain.
        self.connections = [PortConnection(self.clock, self)]
        self._owns_watcher = watcher is None
        self.watcher = watcher if watcher is not None else PortWatcher(self)

        self.port_bar = PortBar(self.watcher, self)
        self.receive_pane = ReceivePane(self, settings=self.settings, clock=self.clock)
        self.connection.pane = self.receive_pane  # the drain keeps the pane's pace
        self.send_pane = SendPane(self.settings, self, outgoing=self.outgoing)
        self.splitter = QSplitter(Qt.Orientation.Vertical, objectName="mainSplitter")
        self.splitter.addWidget(self.receive_pane)
        self.splitter.addWidget(self.send_pane)
        self.splitter.setStretchFactor(0, 4)
        self.splitter.setStretchFactor(1, 1)
        # The plots and the path are built the first time their tab is shown (or asked for):
        # pyqtgraph and four plots were a third of the start-up, and a session that only
        # talks to a chassis never looks at them.  See the plots and odometry_view properties.
        self._plots = self._odometry_view = None
        self.tabs = QTabWidget(objectName="mainTabs")
        self.tabs.addTab(self.splitter, "")
        self.tabs.addTab(QWidget(objectName="plotsPlaceholder"), "")
        self.tabs.addTab(QWidget(objectName="pathPlaceholder"), "")
        self._modes_panel = None  # auto-recharge, docking, lights: see modes_panel
        self.tabs.addTab(QWidget(objectName="modesPlaceholder"), "")
        central = QWidget(self)
        layout = QVBoxLayout(central)
        layout.setContentsMargins(6, 6, 6, 6)
        layout.addWidget(self.port_bar)
        # Record and Marker beside the tabs (in sight on every tab, in room the row has
        # spare), the replay's transport under them (assistant.capture is imported later)
        self.capture = CaptureControls(self, self.connection)
        self.text_log = TextLogControls(self)  # File → Log to text file…
        # the pane's lines, paused or not, go to the text log (if one runs) at every drain
        self.connection.drained.append(self.text_log.follow)
        self.tabs.setCornerWidget(self.capture.record_bar, Qt.Corner.TopRightCorner)
        layout.addWidget(self.tabs, 1)
        # under the tabs, as a player's transport: opening a capture does not move the tabs
        layout.addWidget(self.capture.transport_bar)
        self.setCentralWidget(central)

        # Drive and link quality sit beside every tab: an engineer drives while watching the
        # plots, and the Stop button must always be in reach.
        self.drive_panel = DrivePanel(self.controller, self.settings, self,
                                      drive=self.connection.drive)
        self.link_quality = LinkQuality(self)
        self.readout = LiveReadout(self.session, self, lang=self.lang, clock=self.clock)
        self.connection.pace_followers += [self.receive_pane.set_live_period,
                                           self.readout.set_period]
        self.health = HealthBadges(self.session, self, lang=self.lang,  # health badges
                                   settings=self.settings, clock=self.clock)
        self.connection.core.on_ingest(self.health.add)  # queued while shown, judged at 2 Hz
        self.health.turned_red.connect(  # said again in the new language after a switch
            lambda _why, said=self.health.red_said: self.statusBar().say(said(), 15000))
        # STOP fixed at the dock's top, the sections scrolling under it, each folding to its
        # title (remembered): the window fits a 1280×720 screen (see ui/side_dock.py).
        # (health badges: the verify checks on live telemetry)
        self.dock_body = DockBody(self.drive_panel.stop_area, (
            self.drive_panel, self.readout, self.health, self.link_quality), self)
        for box, key, folded in ((self.drive_panel.axes_box, "velocity", False),
                                 (self.drive_panel.limits_box, "limits", True),
                                 (self.readout, "readout", False),
                                 (self.health, "health", False),
                                 (self.link_quality, "linkQuality", False)):
            box.remember(self.settings, key, folded)
        self.drive_dock = QDockWidget(self, objectName="driveDock")
        self.drive_dock.setWidget(self.dock_body)
        self.drive_dock.setFeatures(QDockWidget.DockWidgetFeature.DockWidgetMovable
                                    | QDockWidget.DockWidgetFeature.DockWidgetFloatable)
        self.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, self.drive_dock)

        # messages cut in the middle to the room the counters leave (ui/elided.py)
        self.setStatusBar(ElidingStatusBar(self))
        self._status_labels = {k: QLabel(objectName=f"status_{k}") for k in
                               ("rate", "bytes", "bad", "stray", "age", "sent")}
        for label in self._status_labels.values():
            # Room for the longest text up front, and a fixed size, so the bar is not laid
            # out at every tick (see ui/steady.py).
            make_steady(label, "0" * 14)
            self.statusBar().addPermanentWidget(label)
        self._build_menus()
        self.baud_offer = BaudOffer(self)  # bytes but no frame: offer the baud finder

        # Tools → Verify chassis…: the dialog (and assistant.verify) made when first asked for;
        # while it runs, its Evidence is fed every traffic item the drain takes.
        self._verify_dialog = None
        self._status_view = self.clock.add("status", self.update_status, STATUS_MS / 1000)
        self._status_view.start()

        self.controller.status_changed.connect(self._on_link_status)
        self.controller.notice.connect(self._on_notice)
        self.watcher.ports_changed.connect(self.controller.ports_changed)  # hotplug: retry now
        self.port_bar.open_requested.connect(self.open_port)
        self.port_bar.close_requested.connect(self.close_port)
        self.port_bar.modem_line_changed.connect(self.controller.set_modem_line)
        self.send_pane.send_requested.connect(self.controller.send)
        self.tabs.currentChanged.connect(self._on_tab)
        # Resuming shows what arrived while paused at once, not at the next frame.
        self.receive_pane.pause_button.toggled.connect(
            lambda _on: self.connection.schedule_drain())

        self._restore()
        self.sessions.restore_last()  # the last session used, as it was at the last close
        self.set_language(lang)  # the panes' field labels, and the catalogs if not yet in
        self.retranslate()
        self.update_status()
        if self._owns_watcher:
            self.watcher.start()

    # -- the connections (one today) -------------------------------------------------------

    @property
    def connection(self) -> PortConnection:
        """The current connection: the port the window's panes show and drive."""
        return self.connections[0]

    @property
    def session(self) -> Session:
        return self.connection.session

    @property
    def controller(self):
        """The current connection's LinkController."""
        return self.connection.controller

    @property
    def outgoing(self) -> Outgoing:
        return self.connection.outgoing

    # -- menus and text --------------------------------------------------------------------

    def _build_menus(self) -> None:
        self.file_menu = self.menuBar().addMenu("")
        self.capture.add_to_menu(self.file_menu)
        self.text_log.add_to_menu(self.file_menu)
        self.sessions = SessionMenu(self)  # File → Sessions (session/profiles.py)
        self.sessions.add_to_menu(self.file_menu)
        self.quit_action = QAction(self, shortcut=QKeySequence.StandardKey.Quit)
        self.quit_action.triggered.connect(self.close)
        self.file_menu.addAction(self.quit_action)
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

    def retranslate(self) -> None:
        self.setWindowTitle(self.tr("WHEELTEC Serial Assistant"))
        self.tabs.setTabText(0, self.tr("Traffic"))
        self.tabs.setTabText(1, self.tr("Plots"))
        self.tabs.setTabText(2, self.tr("Path"))
        self.tabs.setTabText(MODES_TAB, self.tr("Modes"))
        self.drive_dock.setWindowTitle(self.tr("Drive"))
        self.file_menu.setTitle(self.tr("&File"))
        self.quit_action.setText(self.tr("&Quit"))
        self.view_menu.setTitle(self.tr("&View"))
        self.language_menu.setTitle(self.tr("&Language"))
        self.tools_menu.setTitle(self.tr("&Tools"))
        self.verify_action.setText(self.tr("&Verify chassis…"))
        self.help_menu.setTitle(self.tr("&Help"))
        self.about_action.setText(self.tr("&About"))
        self.doctor_action.setText(self.tr("Why is there no &port?"))
        self.receive_pane.retranslate()
        self.capture.retranslate()
        self.text_log.retranslate()
        self.sessions.retranslate()
        if hasattr(self, "_status_view"):
            self.update_status()

    def set_language(self, lang: str) -> None:
        """Switch the window's language live: Qt's catalogs (every widget re-reads its texts
        on the LanguageChange that follows) and the field tables' labels and explanations."""
        if self.translations is not None:
            self.translations.install(lang)
        self.lang = lang
        self.receive_pane.set_language(lang)
        self.send_pane.set_language(lang)
        self.drive_panel.set_language(lang)
        if self._plots is not None:  # one built later takes the language then
            self._plots.set_language(lang)
        self.readout.set_language(lang)
        self.health.set_language(lang)  # health badges
        if self._modes_panel is not None:
            self._modes_panel.set_language(lang)
        action = self.language_actions.get(lang)
        if action is not None:
            action.setChecked(True)
        self.settings.setValue("ui/language", lang)

    def _about(self) -> None:
        QMessageBox.about(self, self.tr("About"), self.tr(
            "<b>WHEELTEC Serial Assistant</b> {version}<br>Decodes, drives and plots WHEELTEC "
            "robot chassis over their serial port.").format(version=__version__))

    # -- the link --------------------------------------------------------------------------

    @Slot(object, bool)
    def open_port(self, settings: LineSettings, reconnect: bool = True) -> None:
        self.capture.before_open(settings)  # the black box (and a waiting recording) listen
        self.send_pane.set_baud(settings.baud)
        self.connection.open(settings, reconnect=reconnect)  # the old link's words drained first

    @Slot()
    def close_port(self) -> None:
        # Every repeat and stream ends first; the link sends zero as it closes, last.
        self.drive_panel.stop_everything(StopCause.PORT_CLOSED)
        self.connection.close()
        self.capture.port_closed()  # a recording of it is complete; a replay is over
        status = self.controller.status
        if status is not None and status.state != LinkState.CLOSED:
            self._on_link_status(LinkStatus(LinkState.CLOSED, status.url, status.device, ""))

    @Slot(object)
    def _on_link_status(self, status: LinkStatus) -> None:
        self.port_bar.show_status(status)
        self.receive_pane.set_link_state(status.state, self.session.log.link_seq)
        self.send_pane.set_link_open(status.state == LinkState.OPEN)
        self.health.set_link_open(status.state == LinkState.OPEN)  # else no data: grey
        self.text_log.link_status(status)  # a lost port is an event line; the log goes on
        if status.state == LinkState.OPEN:
            self.settings.setValue("port/lastUrl", status.url)
            # a port that names its model (sim://mec, a capture's header) sets the drive panel's
            self.drive_panel.set_port_model(model_from_url(status.url)
                                            or self.capture.port_model(status.url))
            self.connection.core.link_opened()

    @Slot(object)
    def _on_notice(self, text: str) -> None:
        self.statusBar().say(lambda: as_text(text, QCoreApplication.translate), 8000)

    @Slot()
    def drain(self) -> None:
        """Move what the link reported into the session and let the visible views sample
        (the current connection's drain: see ui/connection.py)."""
        self.connection.drain()

    def _check_model(self) -> None:
        """Does what the chassis reports fit the drive panel's model?  Each new status frame
        once (the status tick), so a moment's noise is not a verdict."""
        checked = self.connection.core.check_model(self.drive_panel.model.chassis)
        if checked is not None:
            self.drive_panel.show_model_mismatch(*checked)

    def _set_status_text(self, key: str, text: str, style: str = "") -> None:
        label = self._status_labels[key]
        set_steady_text(label, text)
        if label.styleSheet() != style:
            label.setStyleSheet(style)

    def update_status(self) -> None:
        s = self.session.stats.snapshot()
        self.drive_panel.set_flag_stop(self.session.flag_stop)
        self._check_model()
        put = self._set_status_text
        # A closed or lost port has no rate, and the age of its last frame is no warning.
        status = self.controller.status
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
        if self.link_quality.body.isVisible():  # shown and not folded
            self.link_quality.show_stats(s, live)
        self.baud_offer.observe(s, live)

    # -- the pages built when first shown -------------------------------------------------

    @property
    def plots(self):
        """The Plots tab's PlotsPanel; built (and pyqtgraph imported) on first use."""
        if self._plots is None:
            from .plots import PlotsPanel
            self._plots = self._put_page(PLOTS_TAB, PlotsPanel(self.session.telemetry, self,
                                                               lang=self.lang,
                                                               clock=self.clock))
        return self._plots

    @property
    def odometry_view(self):
        """The Path tab's OdometryView; built (and pyqtgraph imported) on first use."""
        if self._odometry_view is None:
            from .odometry_view import OdometryView
            self._odometry_view = self._put_page(PATH_TAB,
                                                 OdometryView(self.session.odometry, self,
                                                                              clock=self.clock))
        return self._odometry_view

    @property
    def modes_panel(self):
        """The Modes tab (auto-recharge, docking speeds, S-series lights); built on first use."""
        if self._modes_panel is None:
            from .modes_panel import ModesPanel
            self._modes_panel = self._put_page(MODES_TAB, ModesPanel(
                self.session, self.controller, self.outgoing, self.settings, self,
                lang=self.lang, clock=self.clock))
        return self._modes_panel

    def _put_page(self, index: int, page: QWidget) -> QWidget:
        """Put a built page where its placeholder was, with its tab's text; the current tab
        stays what it was, and nobody hears of the swap."""
        placeholder, text = self.tabs.widget(index), self.tabs.tabText(index)
        current = self.tabs.currentIndex()
        blocked = self.tabs.blockSignals(True)
        try:
            self.tabs.removeTab(index)
            self.tabs.insertTab(index, page, text)
            self.tabs.setCurrentIndex(current)
        finally:
            self.tabs.blockSignals(blocked)
        placeholder.deleteLater()
        # As settle_memory did for the rest of the window: what the page and pyqtgraph made is
        # put out of the collector's sight, so a full collection does not scan it every time.
        # (Without a collection first: one over pyqtgraph's new objects would be most of the
        # stall of the tab's first look; building a page makes little garbage.)
        gc.freeze()
        return page

    @Slot(int)
    def _on_tab(self, index: int) -> None:
        """Plots and the path redraw at ~30 Hz: feed them that fresh, and only then."""
        if index == PLOTS_TAB:
            self.plots  # noqa: B018 (built on first sight)
        elif index == PATH_TAB:
            self.odometry_view  # noqa: B018
        elif index == MODES_TAB:
            self.modes_panel  # noqa: B018
        self.connection.series_live = index != 0  # not the Traffic tab: sampled at each drain
        self.connection.set_pace(live=index in (PLOTS_TAB, PATH_TAB))

    # -- the guided check (Tools → Verify chassis…) ---------------------------------------

    @Slot()
    def open_verify(self) -> None:
        """Show the guided check; it (and assistant.verify) is built the first time."""
        if self._verify_dialog is None:
            from .verify_dialog import VerifyDialog
            self._verify_dialog = VerifyDialog(self, self.connection)
        self._verify_dialog.show()
        self._verify_dialog.raise_()
        self._verify_dialog.activateWindow()

    def open_doctor(self) -> None:
        """Help → Why is there no port?: the port doctor's report (ui/doctor_dialog.py)."""
        from .doctor_dialog import show_doctor
        show_doctor(self)

    @property
    def verify_evidence(self):
        """The running guided check's Evidence, or None (see PortConnection.set_verifying)."""
        return self.connection.verify_evidence

    def set_verifying(self, evidence) -> None:
        """A guided check starts or ends on the current connection (its set_verifying)."""
        self.connection.set_verifying(evidence)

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
        tab = s.value("window/tab")
        try:
            self.tabs.setCurrentIndex(int(tab))
        except (TypeError, ValueError):
            pass
        state = s.value("window/splitter")
        if isinstance(state, QByteArray):
            self.splitter.restoreState(state)
        pane_state = s.value("window/receiveSplitter")
        if isinstance(pane_state, QByteArray):
            self.receive_pane.splitter.restoreState(pane_state)
        self.port_bar.restore_state(s)

    def save_settings(self) -> None:
        s = self.settings
        s.setValue("window/geometry", self.saveGeometry())
        s.setValue("window/splitter", self.splitter.saveState())
        s.setValue("window/state", self.saveState())
        s.setValue("window/tab", self.tabs.currentIndex())
        s.setValue("window/receiveSplitter", self.receive_pane.splitter.saveState())
        s.setValue("ui/language", self.lang)
        self.port_bar.save_state(s)
        self.sessions.save_on_close()
        s.sync()

    def shutdown(self) -> None:
        """Zero on the wire, threads joined, settings saved.  Safe to call twice."""
        try:
            # (a guided check is ended by it too, and its thread joined before the port closes)
            self.drive_panel.stop_everything(StopCause.WINDOW_CLOSED)  # nothing sends after zero
            if self._verify_dialog is not None:
                self._verify_dialog.shutdown()
        finally:
            self.controller.close()
        self.capture.shutdown()  # the recording's file closed, an export finished
        self.text_log.shutdown()
        if self._owns_watcher:
            self.watcher.stop()
        self.port_bar.shutdown()
        self.clock.stop()
        for connection in self.connections:
            connection.shutdown()

    @qt_override(degrade=lambda self, event: self.shutdown())
    def closeEvent(self, event: QCloseEvent) -> None:
        try:
            self.save_settings()
        finally:
            self.shutdown()  # zero on the wire, whatever saving the settings did
        super().closeEvent(event)

