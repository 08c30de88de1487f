"""Windows only: the USB devices Plug and Play has, through SetupAPI with ctypes, each with
the problem code Device Manager shows as a yellow mark.  pyserial lists COM ports only, so a
chassis whose driver is missing (problem 28) is seen here and nowhere else.  Imported only
on Windows (``environment.windows_pnp_devices``); not testable off Windows.
"""
from __future__ import annotations

import ctypes
import re
from ctypes import wintypes

from .environment import PnpDevice

DIGCF_PRESENT = 0x02
DIGCF_ALLCLASSES = 0x04
SPDRP_DEVICEDESC = 0x00
SPDRP_HARDWAREID = 0x01
SPDRP_FRIENDLYNAME = 0x0C
DN_HAS_PROBLEM = 0x400
CR_SUCCESS = 0
INVALID_HANDLE_VALUE = ctypes.c_void_p(-1).value
_IDS = re.compile(r"VID_([0-9A-F]{4})&PID_([0-9A-F]{4})", re.IGNORECASE)


class _GUID(ctypes.Structure):
    _fields_ = [("Data1", wintypes.DWORD), ("Data2", wintypes.WORD), ("Data3", wintypes.WORD),
                ("Data4", wintypes.BYTE * 8)]


class _DevInfoData(ctypes.Structure):
    _fields_ = [("cbSize", wintypes.DWORD), ("ClassGuid", _GUID), ("DevInst", wintypes.DWORD),
                ("Reserved", ctypes.c_void_p)]


def _api():
    setupapi = ctypes.WinDLL("setupapi")  # type: ignore[attr-defined]
    cfgmgr = ctypes.WinDLL("cfgmgr32")  # type: ignore[attr-defined]
    setupapi.SetupDiGetClassDevsW.restype = ctypes.c_void_p
    setupapi.SetupDiGetClassDevsW.argtypes = [ctypes.c_void_p, wintypes.LPCWSTR,
                                              wintypes.HWND, wintypes.DWORD]
    setupapi.SetupDiEnumDeviceInfo.argtypes = [ctypes.c_void_p, wintypes.DWORD,
                                               ctypes.POINTER(_DevInfoData)]
    setupapi.SetupDiGetDeviceRegistryPropertyW.argtypes = [
        ctypes.c_void_p, ctypes.POINTER(_DevInfoData), wintypes.DWORD,
        ctypes.POINTER(wintypes.DWORD), ctypes.c_void_p, wintypes.DWORD,
        ctypes.POINTER(wintypes.DWORD)]
    setupapi.SetupDiDestroyDeviceInfoList.argtypes = [ctypes.c_void_p]
    cfgmgr.CM_Get_DevNode_Status.argtypes = [ctypes.POINTER(wintypes.ULONG),
                                             ctypes.POINTER(wintypes.ULONG), wintypes.DWORD,
                                             wintypes.ULONG]
    return setupapi, cfgmgr


def _property(setupapi, handle, info, which: int) -> str:
    buffer = ctypes.create_unicode_buffer(1024)
    if not setupapi.SetupDiGetDeviceRegistryPropertyW(handle, ctypes.byref(info), which, None,
                                                      buffer, ctypes.sizeof(buffer), None):
        return ""
    # a REG_MULTI_SZ (the hardware IDs) is NUL-separated: keep every string
    raw = ctypes.wstring_at(ctypes.addressof(buffer), len(buffer))
    return " ".join(s for s in raw.split("\0") if s)


def present_usb_devices() -> list[PnpDevice]:
    setupapi, cfgmgr = _api()
    handle = setupapi.SetupDiGetClassDevsW(None, "USB", None, DIGCF_PRESENT | DIGCF_ALLCLASSES)
    if not handle or handle == INVALID_HANDLE_VALUE:
        return []
    found: list[PnpDevice] = []
    try:
        index = 0
        while True:
            info = _DevInfoData()
            info.cbSize = ctypes.sizeof(_DevInfoData)
            if not setupapi.SetupDiEnumDeviceInfo(handle, index, ctypes.byref(info)):
                break  # ERROR_NO_MORE_ITEMS
            index += 1
            ids = _IDS.search(_property(setupapi, handle, info, SPDRP_HARDWAREID))
            if ids is None:
                continue
            name = (_property(setupapi, handle, info, SPDRP_FRIENDLYNAME)
                    or _property(setupapi, handle, info, SPDRP_DEVICEDESC))
            status, problem = wintypes.ULONG(0), wintypes.ULONG(0)
            code = 0
            if cfgmgr.CM_Get_DevNode_Status(ctypes.byref(status), ctypes.byref(problem),
                                            info.DevInst, 0) == CR_SUCCESS \
                    and status.value & DN_HAS_PROBLEM:
                code = problem.value
            found.append(PnpDevice(int(ids.group(1), 16), int(ids.group(2), 16), name, code))
    finally:
        setupapi.SetupDiDestroyDeviceInfoList(handle)
    return found
