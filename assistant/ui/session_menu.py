"""File → Sessions: save the window's set-up for one robot under a name (port, baud rate,
line settings, chassis model, limits, command rate, preamble, send history, macros), load it
back, rename or delete it; the last one used is loaded at start and kept up to date as the
window closes (CuteCom's sessions work so).  The rules and the storage are
``session/profiles.py``; this reads the widgets into a Profile and puts one back.
"""
from __future__ import annotations

from PySide6.QtCore import QCoreApplication, QObject, Slot
from PySide6.QtGui import QAction, QActionGroup
from PySide6.QtWidgets import QInputDialog, QMessageBox

from ..link.core import LinkState
from ..messages import as_text
from ..protocol.compose import SendEntry
from ..session.macros import load_macros
from ..session.outgoing import StopCause
from ..session.profiles import PORT_KEYS, MemoryStore, Profile, ProfileBook, ProfileError


class SessionMenu(QObject):
    """The Sessions submenu of one window (``window.sessions``)."""

    def __init__(self, window) -> None:
        super().__init__(window)
        self.window = window
        self.book = ProfileBook(window.settings)
        self.current: str | None = self.book.last_used
        self.menu = None
        self._group = QActionGroup(self)
        self.save_action = QAction(window, objectName="saveSessionAction")
        self.save_action.triggered.connect(lambda: self.save(self.current))
        self.save_as_action = QAction(window, objectName="saveSessionAsAction")
        self.save_as_action.triggered.connect(self._ask_save_as)
        self.rename_action = QAction(window, objectName="renameSessionAction")
        self.rename_action.triggered.connect(self._ask_rename)
        self.delete_action = QAction(window, objectName="deleteSessionAction")
        self.delete_action.triggered.connect(self._ask_delete)
        self.session_actions: dict[str, QAction] = {}

    def add_to_menu(self, menu) -> None:
        self.menu = menu.addMenu("")
        self.menu.setObjectName("sessionsMenu")
        self._rebuild()

    def retranslate(self) -> None:
        if self.menu is not None:
            self.menu.setTitle(self.tr("&Sessions"))
        self._rebuild()

    def _rebuild(self) -> None:
        if self.menu is None:
            return
        self.menu.clear()
        for action in self.session_actions.values():
            self._group.removeAction(action)
            action.deleteLater()
        self.session_actions = {}
        name = self.current
        self.save_action.setText(self.tr("Save session “{name}”").format(name=name) if name
                                 else self.tr("Save session"))
        self.save_action.setEnabled(name is not None)
        self.save_as_action.setText(self.tr("Save session as…"))
        self.rename_action.setText(self.tr("Rename session…"))
        self.delete_action.setText(self.tr("Delete session…"))
        for action in (self.rename_action, self.delete_action):
            action.setEnabled(name is not None)
        self.menu.addAction(self.save_action)
        self.menu.addAction(self.save_as_action)
        self.menu.addSeparator()
        if not self.book.names():
            empty = self.menu.addAction(self.tr("(no session saved yet)"))
            empty.setEnabled(False)
        for saved in self.book.names():
            action = QAction(saved, self.window, checkable=True, checked=saved == name)
            action.setObjectName(f"session:{saved}")
            action.triggered.connect(lambda _=False, n=saved: self.load(n))
            self._group.addAction(action)
            self.menu.addAction(action)
            self.session_actions[saved] = action
        self.menu.addSeparator()
        self.menu.addAction(self.rename_action)
        self.menu.addAction(self.delete_action)

    # -- the window's set-up, as a Profile ---------------------------------------------------

    def capture(self) -> Profile:
        w = self.window
        port = MemoryStore()
        w.port_bar.save_state(port)
        drive = w.drive_panel
        return Profile(
            port={k: port[f"port/{k}"] for k in PORT_KEYS if f"port/{k}" in port},
            model=str(drive.model_combo.currentData()),
            max_linear=drive.max_linear.value(), max_angular=drive.max_angular.value(),
            key_speed=drive.key_speed.value(), command_rate_hz=drive.command_rate.value(),
            preamble=drive.preamble_check.isChecked(),
            history=[e.to_strings() for e in w.send_pane.history()],
            macros=[m.to_dict() for m in w.send_pane.macros()])

    def apply(self, p: Profile) -> None:
        w = self.window
        w.port_bar.restore_state(MemoryStore({f"port/{k}": v for k, v in p.port.items()}))
        drive = w.drive_panel
        index = drive.model_combo.findData(p.model)
        if index >= 0:
            drive.model_combo.setCurrentIndex(index)
        for spin, value in ((drive.max_linear, p.max_linear), (drive.max_angular, p.max_angular),
                            (drive.key_speed, p.key_speed),
                            (drive.command_rate, p.command_rate_hz)):
            if value is not None:
                spin.setValue(value)
        if p.preamble is not None:
            drive.preamble_check.setChecked(p.preamble)
        entries = []
        for row in p.history:
            try:
                entries.append(SendEntry.from_strings(row))
            except ValueError:
                pass
        w.send_pane.set_history(entries)
        w.send_pane.set_macros(load_macros(p.macros))

    # -- save, load, rename, delete ---------------------------------------------------------

    def save(self, name: str | None) -> str | None:
        if name is None:
            return None
        try:
            name = self.book.save(name, self.capture())
        except ProfileError as e:
            self._say(as_text(e.args[0], QCoreApplication.translate), bad=True)
            return None
        self.current = name
        self._rebuild()
        self._say(self.tr("Session “{name}” saved.").format(name=name))
        return name

    def load(self, name: str) -> bool:
        """Put the session's set-up in the window.  An open port stays open: the session's
        port and line settings are used at the next Open."""
        try:
            profile = self.book.use(name)
        except ProfileError as e:
            self._say(as_text(e.args[0], QCoreApplication.translate), bad=True)
            self._rebuild()
            return False
        if self.window.outgoing.busy or self.window.drive_panel.armed:
            # new limits, a new model, other macros: what streams now stops first, with zero
            self.window.drive_panel.stop_everything(StopCause.STOP)
        self.apply(profile)
        self.current = name
        self._rebuild()
        status = self.window.controller.status
        if status is not None and status.state != LinkState.CLOSED:
            self._say(self.tr("Session “{name}” loaded; its port settings are used at the "
                              "next Open.").format(name=name))
        else:
            self._say(self.tr("Session “{name}” loaded.").format(name=name))
        return True

    def rename(self, old: str, new: str) -> bool:
        try:
            new = self.book.rename(old, new)
        except ProfileError as e:
            self._say(as_text(e.args[0], QCoreApplication.translate), bad=True)
            return False
        if self.current == old:
            self.current = new
        self._rebuild()
        return True

    def delete(self, name: str) -> bool:
        try:
            self.book.delete(name)
        except ProfileError as e:
            self._say(as_text(e.args[0], QCoreApplication.translate), bad=True)
            return False
        if self.current == name:
            self.current = None
        self._rebuild()
        self._say(self.tr("Session “{name}” deleted.").format(name=name))
        return True

    def restore_last(self) -> None:
        """At start: the last session used, as it was when the window last closed."""
        if self.current is not None and self.current in self.book:
            self.apply(self.book.get(self.current))
        if self.book.problem:
            self._say(self.book.problem, bad=True)

    def save_on_close(self) -> None:
        """The current session follows what was changed in it (CuteCom's way)."""
        if self.current is not None and self.current in self.book:
            self.book.save(self.current, self.capture())

    # -- the dialogs ------------------------------------------------------------------------

    @Slot()
    def _ask_save_as(self) -> None:
        name, ok = QInputDialog.getText(self.window, self.tr("Save session"),
                                        self.tr("Name of the session:"), text=self.current or "")
        if ok:
            self.save(name)

    @Slot()
    def _ask_rename(self) -> None:
        if self.current is None:
            return
        name, ok = QInputDialog.getText(self.window, self.tr("Rename session"),
                                        self.tr("New name:"), text=self.current)
        if ok:
            self.rename(self.current, name)

    @Slot()
    def _ask_delete(self) -> None:
        if self.current is None:
            return
        answer = QMessageBox.question(self.window, self.tr("Delete session"),
                                      self.tr("Delete the session “{name}”?").format(
                                          name=self.current))
        if answer == QMessageBox.StandardButton.Yes:
            self.delete(self.current)

    def _say(self, text: str, bad: bool = False) -> None:
        self.window.statusBar().showMessage(text, 15000 if bad else 8000)
