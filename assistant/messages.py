"""Words the Qt-free layers say to people, translatable without importing Qt.

A ``Message`` is the English text itself (a ``str``: the command line prints it, logs and
tests compare it) that also remembers its template and arguments, so the window can show it
in the user's language: ``QCoreApplication.translate(m.context, m.template).format(**m.args)``.
Templates are marked with ``QT_TRANSLATE_NOOP(context, text)``, which pyside6-lupdate finds
by name and which does nothing at run time.
"""
from __future__ import annotations

from collections.abc import Callable


def QT_TRANSLATE_NOOP(context: str, text: str) -> str:  # noqa: N802 - the name lupdate knows
    return text


class Message(str):
    context: str
    template: str
    args: dict

    def __new__(cls, context: str, template: str, **args: object) -> Message:
        self = super().__new__(cls, template.format(**args))
        self.context, self.template, self.args = context, template, args
        return self

    def translated(self, translate: Callable[[str, str], str]) -> str:
        """In the language ``translate(context, source)`` speaks; English if the translation
        is missing or does not take the same arguments."""
        args = {k: v.translated(translate) if isinstance(v, Message) else v
                for k, v in self.args.items()}
        try:
            return translate(self.context, self.template).format(**args)
        except (KeyError, IndexError, ValueError):
            return str(self)


def as_text(value: object, translate: Callable[[str, str], str]) -> str:
    """A Message in the user's language, anything else as it is."""
    return value.translated(translate) if isinstance(value, Message) else str(value)


class Both(str):
    """A sentence a Qt-free layer says with its Chinese beside it, as the field tables and the
    checks carry theirs: the ``str`` itself is the English (a report, the command line and the
    logs keep it), ``get(lang)`` is what the window shows."""

    zh: str

    def __new__(cls, en: str, zh: str) -> Both:
        self = super().__new__(cls, en)
        self.zh = zh
        return self

    def get(self, lang: str = "en") -> str:
        return self.zh if lang.lower().startswith("zh") else str(self)

    def __reduce__(self):  # copies and pickles keep both languages
        return (Both, (str(self), self.zh))


def in_language(value: object, lang: str) -> str:
    """A Both (or a field table's Text) in ``lang``; anything else as it is."""
    get = getattr(value, "get", None)
    if isinstance(value, Both) or (callable(get) and hasattr(value, "zh")):
        return get(lang)
    return str(value)


def reason_of(error: BaseException) -> object:
    """What an exception says: its Message when it was raised with one (``str(error)`` would
    keep the English only), else its text."""
    first = error.args[0] if len(error.args) == 1 else None
    return first if isinstance(first, (Message, Both)) else str(error)
