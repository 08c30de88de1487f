"""Texts that change a few times a second without laying the window out each time.

A QLabel whose size may change asks its layout to run again at every setText, and the dock or
the status bar it sits in is then laid out whole: at 2-4 refreshes a second that was a sizeable
share of the window's CPU at 100 frames/s.  A label of fixed size only repaints itself.  Here
the width is fixed at the widest text seen so far (it grows, rarely, and never shrinks, so the
layout does not jump either)."""
from __future__ import annotations

from PySide6.QtWidgets import QLabel

PADDING_PX = 8


def make_steady(label: QLabel, sample: str) -> QLabel:
    """Fix the label's size to fit ``sample`` (the longest text expected)."""
    label.setFixedSize(label.fontMetrics().horizontalAdvance(sample) + PADDING_PX,
                       label.sizeHint().height())
    return label


def set_steady_text(label: QLabel, text: str) -> None:
    """setText on a steady label; widens it once if the text does not fit."""
    if label.text() == text:
        return
    need = label.fontMetrics().horizontalAdvance(text) + PADDING_PX
    if need > label.width() and need > label.minimumWidth():
        label.setFixedWidth(need)
    label.setText(text)
