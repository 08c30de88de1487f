"""The doctor's report as text for a person, in English or Chinese, and which of the two the
user's system speaks.  Commands are never wrapped: they are copied and pasted."""
from __future__ import annotations

import os
import sys
from typing import Mapping

from .findings import NOTE, OK, PROBLEM, Report

PLATFORMS = {"linux": "Linux", "win32": "Windows", "darwin": "macOS"}
_LEVEL = {"en": {OK: "ok", NOTE: "note", PROBLEM: "PROBLEM"},
          "zh": {OK: "正常", NOTE: "提示", PROBLEM: "问题"}}
_WORDS = {
    "en": {"title": "Port doctor ({platform}){port}", "port": ": {port}", "fix": "fix:",
           "usable": "Result: {ports} can be opened.",
           "none": "Result: no chassis port can be opened yet; do the fix of the first "
                   "PROBLEM above, then run the doctor again."},
    "zh": {"title": "串口诊断（{platform}）{port}", "port": "：{port}", "fix": "解决：",
           "usable": "结论：{ports} 可以打开。",
           "none": "结论：还没有可以打开的底盘串口；先按上面第一个“问题”的解决办法做，"
                   "然后再运行一次诊断。"},
}


def user_language(environ: Mapping[str, str] | None = None, platform: str = sys.platform) -> str:
    """"zh" when the user's locale is Chinese, else "en": POSIX's LC_ALL, LC_MESSAGES, LANG
    (the first one set decides) and LANGUAGE; Windows' UI language."""
    environ = os.environ if environ is None else environ
    if platform == "win32" and environ is os.environ:
        try:
            import ctypes
            langid = ctypes.windll.kernel32.GetUserDefaultUILanguage()  # type: ignore[attr-defined]
            return "zh" if langid & 0x3FF == 0x04 else "en"  # LANG_CHINESE
        except (AttributeError, OSError):
            pass
    for name in ("LC_ALL", "LC_MESSAGES", "LANG"):
        value = environ.get(name)
        if value:
            if value.lower().startswith("zh"):
                return "zh"
            break
    first = (environ.get("LANGUAGE") or "").split(":")[0]
    return "zh" if first.lower().startswith("zh") else "en"


def render_text(report: Report, lang: str = "en") -> str:
    lang = "zh" if lang.startswith("zh") else "en"
    words, levels = _WORDS[lang], _LEVEL[lang]
    cells = 2 if lang == "zh" else 1  # a Chinese character takes two terminal columns
    width = max(len(v) for v in levels.values()) * cells + 2
    port = words["port"].format(port=report.port) if report.port else ""
    lines = [words["title"].format(platform=PLATFORMS.get(report.platform, report.platform),
                                   port=port)]
    for f in report.findings:
        label = levels[f.level]
        pad = " " * (width - len(label) * cells)
        lines.append(f"  {label}{pad}{f.said.get(lang)}")
        if f.fix is not None:
            gap = "" if lang == "zh" else " "  # after a full-width colon no space is needed
            lines.append(f"  {' ' * width}{words['fix']}{gap}{f.fix.get(lang)}")
    lines.append("")
    if report.usable:
        sep = "、" if lang == "zh" else ", "
        lines.append(words["usable"].format(ports=sep.join(report.usable)))
    else:
        lines.append(words["none"])
    return "\n".join(lines) + "\n"
