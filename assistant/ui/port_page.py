"""One port's views in the window: its port bar, its tabs (traffic, plots, path, modes) with
the record bar and the replay's transport, and its side dock's body (STOP, drive, readout,
health badges, link quality), all over one ``PortConnection``.  The window holds a page per
open port (ui/main_window.py: a connection tab each when there are several); what is the
window's (menus, the status bar, the language, the display clock) it asks the window for.

A page offers the window's names to the helpers it builds (``settings``, ``clock``,
``statusBar()``, ``port_bar``, ``drive_panel``, ``close_port`` …), so the capture controls, the
guided check and the text log work on it as they did on the window, a port each.
Which thread: the GUI thread.
"""
from __future__ import annotations

import gc
import os
from typing import Callable

from PySide6.QtCore import QByteArray, QCoreApplication, QSettings, Qt, Signal, Slot
from PySide6.QtWidgets import QSplitter, QTabWidget, QVBoxLayout, QWidget

from ..chassis_models import model_from_url
from ..link import LineSettings, LinkState, LinkStatus
from ..messages import as_text
from ..session import Session
from ..session.outgoing import Outgoing, StopCause
from .capture_controls import CaptureControls
from .connection import PortConnection
from .display_clock import ClockView, DisplayClock
from .drive_panel import DrivePanel
from .health_badges import HealthBadges
from .hotplug import PortWatcher
from .link_quality import LinkQuality
from .port_bar import PortBar
from .readout import LiveReadout
from .receive_pane import ReceivePane
from .send_pane import SendPane
from .side_dock import DockBody

PLOTS_TAB, PATH_TAB, MODES_TAB = 1, 2, 3  # the tabs after Traffic, built when first shown


class PageClock:
    """The window's display clock as one page sees it: the views the page's widgets add are
    remembered, so closing the page takes them all off the clock (a closed tab's views must
    not have turns on widgets that are gone).  Everything else is the window's clock."""

    def __init__(self, clock: DisplayClock) -> None:
        self.clock = clock
        self.views: list[ClockView] = []

    def add(self, name: str, callback: Callable[[], object], period: float) -> ClockView:
        view = self.clock.add(name, callback, period)
        self.views.append(view)
        return view

    def remove(self, view: ClockView) -> None:
        self.clock.remove(view)
        if view in self.views:
            self.views.remove(view)

    def forget(self) -> None:
        """The page closes: none of its views has a turn again."""
        for view in self.views:
            view.active = False
            self.clock.remove(view)
        self.views.clear()

    def __getattr__(self, name: str):
        return getattr(self.clock, name)


class PortPage(QWidget):
    """One port's views over its connection (see the module's docstring).  Signals:
    ``title_changed()`` when the port, its model or its state changed (the connection tab's
    text), ``link_status(LinkStatus)`` for the window's status bar."""

    title_changed = Signal()
    link_status = Signal(object)

    def __init__(self, main_window, watcher: PortWatcher, *, name: str = "") -> None:
        super().__init__(main_window)
        self.main_window = main_window
        self.settings: QSettings = main_window.settings
        self.clock = PageClock(main_window.clock)
        self.connection = PortConnection(self.clock, self, name=name)
        self.link_state: LinkState | None = None  # as its link last reported (the tab's mark)

        self.port_bar = PortBar(watcher, self)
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
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.port_bar)
        # Record and Marker beside the tabs (in sight on every tab, in room the row has
        # spare), the replay's transport under them (assistant.capture is imported later)
        self.capture = CaptureControls(self, self.connection)
        self.capture.port_tag = lambda: main_window.port_tag(self)  # one capture per port
        # several ports: one capture of all of them, and a replay page per stream of one
        self.capture.all_ports = lambda: [page.capture for page in main_window.pages]
        self.capture.open_streams = lambda path, streams: main_window.open_capture_streams(
            self, path, streams)
        self.tabs.setCornerWidget(self.capture.record_bar, Qt.Corner.TopRightCorner)
        layout.addWidget(self.tabs, 1)
        # under the tabs, as a player's transport: opening a capture does not move the tabs
        layout.addWidget(self.capture.transport_bar)

        # Drive and link quality sit beside every tab (the window's dock shows the page's):
        # an engineer drives while watching the plots, and the Stop button must be in reach.
        self.drive_panel = DrivePanel(self.controller, self.settings, self,
                                      drive=self.connection.drive)
        # STOP, Space and Esc stop every port of the window, not this one only
        self.drive_panel.stop_hook = main_window.stop_all
        self.link_quality = LinkQuality(self)
        self.readout = LiveReadout(self.session, self, lang=self.lang, clock=self.clock)
        self.connection.pace_followers += [self.receive_pane.set_live_period,
                                           self.readout.set_period]
        self.health = HealthBadges(self.session, self, lang=self.lang,  # health badges
                                   settings=self.settings, clock=self.clock)
        self.connection.core.on_ingest(self.health.add)  # taken in while shown, judged at 2 Hz
        self.connection.show_followers.append(self.health.set_period)
        self.health.turned_red.connect(self._say_red)
        # STOP fixed at the dock's top, the sections scrolling under it, each folding to its
        # title (remembered): the window fits a 1280×720 screen (see ui/side_dock.py).
        self.dock_body = DockBody(self.drive_panel.stop_area, (
            self.drive_panel, self.readout, self.health, self.link_quality), self)
        for box, key, folded in ((self.drive_panel.axes_box, "velocity", False),
                                 (self.drive_panel.limits_box, "limits", True),
                                 (self.readout, "readout", False),
                                 (self.health, "health", False),
                                 (self.link_quality, "linkQuality", False)):
            box.remember(self.settings, key, folded)

        # Tools → Verify chassis… on this port: the dialog (and assistant.verify) made when
        # first asked for; one run at a time on a port, each port its own.
        self._verify_dialog = None

        self.controller.status_changed.connect(self._on_link_status)
        self.controller.notice.connect(self._on_notice)
        watcher.ports_changed.connect(self.controller.ports_changed)  # hotplug: retry now
        self.port_bar.open_requested.connect(self.open_port)
        self.port_bar.close_requested.connect(self.close_port)
        self.port_bar.modem_line_changed.connect(self.controller.set_modem_line)
        self.send_pane.send_requested.connect(self.controller.send)
        self.tabs.currentChanged.connect(self._on_tab)
        # Resuming shows what arrived while paused at once, not at the next frame.
        self.receive_pane.pause_button.toggled.connect(
            lambda _on: self.connection.schedule_drain())

    # -- what the page asks the window for ----------------------------------------------------

    @property
    def lang(self) -> str:
        return self.main_window.lang

    def statusBar(self):  # noqa: N802 - the window's name, for the helpers built on a page
        return self.main_window.statusBar()

    @property
    def session(self) -> Session:
        return self.connection.session

    @property
    def controller(self):
        """This port's LinkController."""
        return self.connection.controller

    @property
    def outgoing(self) -> Outgoing:
        return self.connection.outgoing

    # -- its name ---------------------------------------------------------------------------

    def port_name(self) -> str:
        """The port as a person names it (the device's base name, a URL as it is), or ''."""
        status = self.controller.status
        if status is None or status.state == LinkState.CLOSED:
            return ""
        where = self.capture.replayed_port() or status.device or status.url
        return os.path.basename(where) if where.startswith(("/dev/", "\\\\.\\")) else where

    def title(self) -> str:
        """The connection tab's text: the port and the model it is driven as (what the port
        names, a capture's header, or the person's pick), its state when not open."""
        name = self.port_name()
        if not name:
            return self.tr("No port")
        text = f"{name} · {self.drive_panel.model.chassis}"
        if self.link_state in (LinkState.LOST, LinkState.RECONNECTING):
            text += " — " + self.tr("lost")
        return text

    # -- text -------------------------------------------------------------------------------

    def retranslate(self) -> None:
        self.tabs.setTabText(0, self.tr("Traffic"))
        self.tabs.setTabText(1, self.tr("Plots"))
        self.tabs.setTabText(2, self.tr("Path"))
        self.tabs.setTabText(MODES_TAB, self.tr("Modes"))
        self.receive_pane.retranslate()
        self.capture.retranslate()
        self.title_changed.emit()

    def set_language(self, lang: str) -> None:
        self.receive_pane.set_language(lang)
        self.send_pane.set_language(lang)
        self.drive_panel.set_language(lang)
        if self._plots is not None:  # one built later takes the language then
            self._plots.set_language(lang)
        self.readout.set_language(lang)
        self.health.set_language(lang)  # health badges
        if self._modes_panel is not None:
            self._modes_panel.set_language(lang)

    # -- the link ---------------------------------------------------------------------------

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
        self.link_state = status.state
        self.port_bar.show_status(status)
        self.receive_pane.set_link_state(status.state, self.session.log.link_seq)
        self.send_pane.set_link_open(status.state == LinkState.OPEN)
        self.health.set_link_open(status.state == LinkState.OPEN)  # else no data: grey
        if status.state == LinkState.OPEN:
            self.settings.setValue("port/lastUrl", status.url)
            # a port that names its model (sim://mec, a capture's header) sets the drive panel's
            self.drive_panel.set_port_model(model_from_url(status.url)
                                            or self.capture.port_model(status.url))
            self.connection.core.link_opened()
        self.link_status.emit(status)
        self.title_changed.emit()

    @Slot(object)
    def _on_notice(self, text: str) -> None:
        prefix = self.main_window.notice_prefix(self)
        self.statusBar().say(lambda: prefix + as_text(text, QCoreApplication.translate), 8000)

    def _say_red(self, _why) -> None:
        """A badge turned red: said in the status bar (again in the new language after a
        switch), with the port's name when there are several."""
        said, prefix = self.health.red_said(), self.main_window.notice_prefix(self)
        self.statusBar().say(lambda: prefix + said(), 15000)

    @Slot()
    def drain(self) -> None:
        """Move what the link reported into the session and let the visible views sample
        (see ui/connection.py)."""
        self.connection.drain()

    def check_model(self) -> None:
        """Does what the chassis reports fit the drive panel's model?  Each new status frame
        once (the status tick), so a moment's noise is not a verdict."""
        checked = self.connection.core.check_model(self.drive_panel.model.chassis)
        if checked is not None:
            self.drive_panel.show_model_mismatch(*checked)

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

    # -- the guided check on this port ------------------------------------------------------

    def open_verify(self) -> None:
        if self._verify_dialog is None:
            from .verify_dialog import VerifyDialog
            self._verify_dialog = VerifyDialog(self, self.connection)
        self._verify_dialog.show()
        self._verify_dialog.raise_()
        self._verify_dialog.activateWindow()

    @property
    def verify_evidence(self):
        """The running guided check's Evidence, or None (see PortConnection.set_verifying)."""
        return self.connection.verify_evidence

    def set_verifying(self, evidence) -> None:
        self.connection.set_verifying(evidence)

    # -- settings and closing --------------------------------------------------------------

    def restore(self, s: QSettings) -> None:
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

    def save(self, s: QSettings) -> None:
        s.setValue("window/splitter", self.splitter.saveState())
        s.setValue("window/tab", self.tabs.currentIndex())
        s.setValue("window/receiveSplitter", self.receive_pane.splitter.saveState())
        self.port_bar.save_state(s)

    def stop_sending(self, cause: StopCause) -> None:
        """Zero on the wire (when the cause calls for it) and a guided check ended, its thread
        joined, before the port closes."""
        try:
            self.drive_panel.stop_everything(cause)  # nothing sends after zero
        finally:
            if self._verify_dialog is not None:
                self._verify_dialog.shutdown()

    def shutdown(self, cause: StopCause = StopCause.WINDOW_CLOSED) -> None:
        """Zero on the wire, threads joined, its views off the clock.  Safe to call twice."""
        try:
            self.stop_sending(cause)
        finally:
            self.controller.close()  # (the link sends zero as it closes)
        self.capture.shutdown()  # the recording's file closed, an export finished
        self.port_bar.shutdown()
        self.connection.shutdown()
        self.clock.forget()


__all__ = ["MODES_TAB", "PATH_TAB", "PLOTS_TAB", "PageClock", "PortPage"]
