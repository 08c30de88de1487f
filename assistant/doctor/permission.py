"""POSIX: may this user open the port?  The device node's owner, group and mode against the
user's groups in this login session (``os.getgroups``) and in the login database (what the
next login gets): added to ``dialout`` but not logged in again is its own finding."""
from __future__ import annotations

import os
import stat

from ..protocol.fields import Text
from .findings import OK, PROBLEM, Finding
from .scene import Scene

RELOGIN = Text("Log out and back in (or restart the computer): a login session keeps the "
               "groups it started with. For this terminal only: newgrp {group}",
               "注销后重新登录（或重启电脑）：登录会话只有它开始时的用户组。只对当前终端："
               "newgrp {group}")


def check(scene: Scene) -> list[Finding]:
    found = []
    for node in scene.candidates():
        found += _node(scene, node)
    return found


def can_open(st: os.stat_result, uid: int, groups: frozenset[int]) -> bool:
    """Whether read and write are allowed by the node's mode (root may do anything)."""
    mode = st.st_mode
    if uid == 0:
        return True
    if st.st_uid == uid:
        return mode & 0o600 == 0o600
    if st.st_gid in groups:
        return mode & 0o060 == 0o060
    return mode & 0o006 == 0o006


def _node(scene: Scene, node: str) -> list[Finding]:
    env = scene.env
    try:
        st = env.stat(node)
    except OSError:
        return [_missing(scene, node)]
    group = env.group_name(st.st_gid)
    mode = stat.filemode(st.st_mode)
    facts = {"mode": mode, "uid": st.st_uid, "gid": st.st_gid, "group": group,
             "session_groups": sorted(env.session_groups),
             "login_groups": sorted(env.login_groups) if env.login_groups is not None else None}
    if can_open(st, env.uid, env.session_groups):
        return [Finding("permission", OK,
                        Text(f"{node} ({mode}, group {group}): you may open it.",
                             f"{node}（{mode}，用户组 {group}）：你有权限打开它。"),
                        port=node, facts=facts)]
    if st.st_mode & 0o060 != 0o060:  # the group cannot use it either: the rule sets that
        return [Finding(
            "permission", PROBLEM,
            Text(f"{node} ({mode}, group {group}) may be opened by its owner only.",
                 f"{node}（{mode}，用户组 {group}）只有所有者能打开。"),
            Text("Install the udev rule (group dialout, mode 0660): wheeltec-assistant "
                 "udev-rule | sudo tee /etc/udev/rules.d/99-wheeltec.rules , then replug",
                 "安装 udev 规则（用户组 dialout，权限 0660）：wheeltec-assistant udev-rule | "
                 "sudo tee /etc/udev/rules.d/99-wheeltec.rules ，然后重新插拔"),
            port=node, facts=facts)]
    if env.login_groups is not None and st.st_gid in env.login_groups:
        return [Finding(
            "permission", PROBLEM,
            Text(f"{node} belongs to group {group} ({mode}). You were added to {group}, but "
                 f"this login session started before that and does not have it yet.",
                 f"{node} 属于用户组 {group}（{mode}）。你已经加入了 {group}，但当前登录会话"
                 f"是在那之前开始的，还没有这个组。"),
            Text(RELOGIN.en.format(group=group), RELOGIN.zh.format(group=group)),
            port=node, facts=facts)]
    return [Finding(
        "permission", PROBLEM,
        Text(f"{node} belongs to group {group} ({mode}), and you ({env.user}) are not in it.",
             f"{node} 属于用户组 {group}（{mode}），而你（{env.user}）不在这个组里。"),
        Text(f"sudo usermod -aG {group} {env.user} , then log out and back in",
             f"sudo usermod -aG {group} {env.user} ，然后注销并重新登录"),
        port=node, facts=facts)]


def _missing(scene: Scene, node: str) -> Finding:
    if scene.port and node == scene.port and scene.tty_of_port() is None:
        return Finding(
            "port", PROBLEM,
            Text(f"{node} does not exist.", f"{node} 不存在。"),
            Text("Pick a port that exists: wheeltec-assistant ports (or see the findings "
                 "above for why the chassis has none)",
                 "选择一个存在的串口：wheeltec-assistant ports（或看上面的结果，了解底盘为什么没有串口）"),
            port=node)
    return Finding(
        "permission", PROBLEM,
        Text(f"The kernel made the port {os.path.basename(node)}, but there is no device node "
             f"{node}.",
             f"内核已经创建了串口 {os.path.basename(node)}，但没有设备文件 {node}。"),
        Text("sudo udevadm trigger  (or unplug and replug the chassis)",
             "sudo udevadm trigger  （或拔插一次底盘）"),
        port=node)
