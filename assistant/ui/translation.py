"""The window's languages: loading the compiled Qt translations shipped inside the package
(ours and Qt's own for standard dialogs), switching them live, and the language the system
asks for.  The field tables carry their own two languages; this is for everything else.

The command line stays in English on purpose (its output is pasted into issues and scripts
grep it); only its field annotations follow ``--lang``.
"""
from __future__ import annotations

from importlib import resources

from PySide6.QtCore import QCoreApplication, QLibraryInfo, QLocale, QTranslator

# The languages the window speaks: code -> Qt locale name of the .qm file.
LANGUAGES = {"en": "en", "zh": "zh_CN"}
CATALOG = "wheeltec_assistant"


def system_language() -> str:
    return "zh" if QLocale.system().language() == QLocale.Language.Chinese else "en"


def catalog_path(lang: str) -> str:
    """Where the compiled catalog of ``lang`` sits inside the installed package."""
    return str(resources.files("assistant") / "translations" / f"{CATALOG}_{LANGUAGES[lang]}.qm")


class Translations:
    """Installs one language at a time; installing another replaces it, and Qt sends every
    widget a LanguageChange event, on which it re-reads its texts."""

    def __init__(self, app: QCoreApplication) -> None:
        self.app = app
        self.lang: str | None = None
        self._installed: list[QTranslator] = []

    def install(self, lang: str) -> bool:
        """Switch to ``lang``; False (and English) when its catalog cannot be loaded.  The
        language already in is left as it is: installing it again would send every widget a
        LanguageChange for nothing (at start-up the whole window set its texts a second time,
        in the first turn of the event loop, before its first paint)."""
        if lang not in LANGUAGES:
            raise ValueError(f"no such language {lang!r}; choose from {', '.join(LANGUAGES)}")
        if lang == self.lang and self._installed:
            return True
        for t in self._installed:
            self.app.removeTranslator(t)
        self._installed.clear()
        ours = QTranslator(self.app)
        ok = ours.load(catalog_path(lang))
        if ok:
            self.app.installTranslator(ours)
            self._installed.append(ours)
        qt = QTranslator(self.app)
        qt_dir = QLibraryInfo.path(QLibraryInfo.LibraryPath.TranslationsPath)
        if lang != "en" and qt.load(f"qtbase_{LANGUAGES[lang]}", qt_dir):
            self.app.installTranslator(qt)  # the standard dialogs' buttons
            self._installed.append(qt)
        self.lang = lang if ok else "en"
        return ok
