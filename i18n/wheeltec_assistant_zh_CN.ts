<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE TS>
<TS version="2.1" language="zh_CN">
<context>
    <name>BaudOffer</name>
    <message>
        <source>Finding the baud rate (listening, sending nothing)…</source>
        <translation>正在查找波特率（只监听，不发送）…</translation>
    </message>
    <message>
        <source>Bytes but no valid frame: find the baud rate</source>
        <translation>有数据但没有有效帧：查找波特率</translation>
    </message>
    <message>
        <source>The baud rate could not be looked for: {error}</source>
        <translation>无法查找波特率：{error}</translation>
    </message>
    <message>
        <source>{port} speaks at {baud} baud: reopened at that rate.</source>
        <translation>{port} 的波特率是 {baud}：已按这个波特率重新打开。</translation>
    </message>
</context>
<context>
    <name>CaptureControls</name>
    <message>
        <source>&amp;Record</source>
        <translation>录制(&amp;R)</translation>
    </message>
    <message>
        <source>&amp;Marker</source>
        <translation>标记(&amp;M)</translation>
    </message>
    <message>
        <source>Recording &amp;folder…</source>
        <translation>录制文件夹(&amp;F)…</translation>
    </message>
    <message>
        <source>Record every port into one capture</source>
        <translation>将所有端口录制到同一个捕获文件</translation>
    </message>
    <message>
        <source>On: Record with several ports open writes one capture holding a stream per port, on one clock. Off: each port records a capture of its own, named after it.</source>
        <translation>开：打开多个端口时，录制写入同一个捕获文件，每个端口一路数据流，共用一个时钟。关：每个端口各自录制一个以端口命名的捕获文件。</translation>
    </message>
    <message>
        <source>Save the last 10 minutes…</source>
        <translation>保存最近 10 分钟…</translation>
    </message>
    <message>
        <source>The window always keeps the last 10 minutes of traffic in memory; save them as a capture</source>
        <translation>窗口始终在内存中保留最近 10 分钟的通信；把它们保存为一个捕获文件</translation>
    </message>
    <message>
        <source>&amp;Open capture…</source>
        <translation>打开捕获文件(&amp;O)…</translation>
    </message>
    <message>
        <source>&amp;Close capture</source>
        <translation>关闭捕获文件(&amp;C)</translation>
    </message>
    <message>
        <source>&amp;Export…</source>
        <translation>导出(&amp;E)…</translation>
    </message>
    <message>
        <source>Not sent: this port is a replayed capture, it takes no commands. Close the capture to talk to a chassis.</source>
        <translation>未发送：此端口是回放的捕获文件，不接受任何命令。关闭捕获文件后才能与底盘通信。</translation>
    </message>
    <message>
        <source>Recording folder</source>
        <translation>录制文件夹</translation>
    </message>
    <message>
        <source>Recordings go to %1</source>
        <translation>录制文件保存到 %1</translation>
    </message>
    <message>
        <source>A replay is not recorded again: close the capture first.</source>
        <translation>回放不会再次录制：请先关闭捕获文件。</translation>
    </message>
    <message>
        <source>Cannot record into %1: %2. Choose another folder in File → Recording folder…</source>
        <translation>无法录制到 %1：%2。请在“文件 → 录制文件夹…”中选择其他文件夹</translation>
    </message>
    <message>
        <source>Record</source>
        <translation>录制</translation>
    </message>
    <message>
        <source>Recording %1 ports into one capture: %2</source>
        <translation>正在将 %1 个端口录制到同一个捕获文件：%2</translation>
    </message>
    <message>
        <source>Recording to %1</source>
        <translation>正在录制到 %1</translation>
    </message>
    <message>
        <source>Recording saved (%1): %2</source>
        <translation>录制已保存（%1）：%2</translation>
    </message>
    <message>
        <source>Recording stopped: nothing was recorded (no port was open).</source>
        <translation>录制已停止：没有录到任何内容（没有打开的端口）。</translation>
    </message>
    <message>
        <source>Recording stopped: %1. What was recorded until then is kept in %2; the port stays open.</source>
        <translation>录制已停止：%1。此前录制的内容保留在 %2 中；端口保持打开。</translation>
    </message>
    <message>
        <source>marker %1</source>
        <translation>标记 %1</translation>
    </message>
    <message>
        <source>Marker “%1” at %2 in the recording</source>
        <translation>标记“%1”位于录制的 %2 处</translation>
    </message>
    <message>
        <source>Marker “%1” kept in the black box</source>
        <translation>标记“%1”已记入黑匣子</translation>
    </message>
    <message>
        <source>No marker: nothing is being recorded yet.</source>
        <translation>未加标记：目前还没有录制任何内容。</translation>
    </message>
    <message>
        <source>Record the traffic into a new file in %1 (Ctrl+R)</source>
        <translation>把通信录制到 %1 中的新文件（Ctrl+R）</translation>
    </message>
    <message>
        <source>Recording to %1. Click to stop.</source>
        <translation>正在录制到 %1。点击停止。</translation>
    </message>
    <message>
        <source>The black box is empty: nothing has been received yet.</source>
        <translation>黑匣子是空的：还没有收到任何数据。</translation>
    </message>
    <message>
        <source>Save the last 10 minutes</source>
        <translation>保存最近 10 分钟</translation>
    </message>
    <message>
        <source>Captures (*.wtcap)</source>
        <translation>捕获文件 (*.wtcap)</translation>
    </message>
    <message>
        <source>The black box could not be saved: %1</source>
        <translation>黑匣子无法保存：%1</translation>
    </message>
    <message>
        <source>Saved the last %1 (%2 records) to %3</source>
        <translation>已把最近 %1（%2 条记录）保存到 %3</translation>
    </message>
    <message>
        <source>Open capture</source>
        <translation>打开捕获文件</translation>
    </message>
    <message>
        <source>Captures (*.wtcap);;All files (*)</source>
        <translation>捕获文件 (*.wtcap);;所有文件 (*)</translation>
    </message>
    <message>
        <source>Cannot open the capture: %1</source>
        <translation>无法打开捕获文件：%1</translation>
    </message>
    <message>
        <source>Replaying %1: %2 long, %3 markers</source>
        <translation>正在回放 %1：时长 %2，%3 个标记</translation>
    </message>
    <message>
        <source>the file is damaged: %1</source>
        <translation>文件已损坏：%1</translation>
    </message>
    <message>
        <source>the file ends early: %1</source>
        <translation>文件提前结束：%1</translation>
    </message>
    <message>
        <source>Closed %1 for the replay.</source>
        <translation>已关闭 %1，以便回放。</translation>
    </message>
    <message>
        <source>Replay: %1</source>
        <translation>回放：%1</translation>
    </message>
    <message>
        <source>The replay has ended.</source>
        <translation>回放已结束。</translation>
    </message>
    <message>
        <source>The open capture: %1</source>
        <translation>打开的捕获文件：%1</translation>
    </message>
    <message>
        <source>The last recording: %1</source>
        <translation>最近一次录制：%1</translation>
    </message>
    <message>
        <source>The black box (the last 10 minutes)</source>
        <translation>黑匣子（最近 10 分钟）</translation>
    </message>
    <message>
        <source>Nothing exported: choose a capture and where to save it.</source>
        <translation>未导出：请选择捕获文件和保存位置。</translation>
    </message>
    <message>
        <source>Not exported: %1</source>
        <translation>未导出：%1</translation>
    </message>
    <message>
        <source>Export failed: %1</source>
        <translation>导出失败：%1</translation>
    </message>
    <message>
        <source>Exported %1 packets to %2</source>
        <translation>已导出 %1 个数据包到 %2</translation>
    </message>
    <message>
        <source>Exported %1 frames to %2</source>
        <translation>已导出 %1 帧到 %2</translation>
    </message>
    <message>
        <source>the capture ends early: %1</source>
        <translation>捕获文件提前结束：%1</translation>
    </message>
    <message>
        <source>Export</source>
        <translation>导出</translation>
    </message>
    <message>
        <source>Working on the capture…</source>
        <translation>正在处理捕获文件…</translation>
    </message>
</context>
<context>
    <name>DoctorDialog</name>
    <message>
        <source>Why is there no port?</source>
        <translation>为什么没有串口？</translation>
    </message>
    <message>
        <source>Check again</source>
        <translation>再检查一次</translation>
    </message>
    <message>
        <source>Copy</source>
        <translation>复制</translation>
    </message>
    <message>
        <source>Checking the USB devices, drivers and ports…</source>
        <translation>正在检查 USB 设备、驱动和串口…</translation>
    </message>
    <message>
        <source>The check failed: {error}</source>
        <translation>检查失败：{error}</translation>
    </message>
    <message>
        <source>A chassis port can be opened: {ports}</source>
        <translation>可以打开的底盘串口：{ports}</translation>
    </message>
    <message>
        <source>No chassis port can be opened yet. Do the fix under the first PROBLEM, then press Check again.</source>
        <translation>还没有可以打开的底盘串口。先按第一个“问题”下面的解决办法做，然后点“再检查一次”。</translation>
    </message>
</context>
<context>
    <name>DrivePanel</name>
    <message>
        <source>Differential (diff)</source>
        <translation>差速（diff）</translation>
    </message>
    <message>
        <source>Ackermann (akm)</source>
        <translation>阿克曼（akm）</translation>
    </message>
    <message>
        <source>Mecanum (mec)</source>
        <translation>麦轮（mec）</translation>
    </message>
    <message>
        <source>Omni, 3 wheels (omni)</source>
        <translation>三轮全向（omni）</translation>
    </message>
    <message>
        <source>Four-wheel drive (4wd)</source>
        <translation>四驱（4wd）</translation>
    </message>
    <message>
        <source>Chassis:</source>
        <translation>底盘类型：</translation>
    </message>
    <message>
        <source>The car model the firmware was built for: it decides which axes move the robot</source>
        <translation>固件对应的车型：决定哪些轴能让机器人运动</translation>
    </message>
    <message>
        <source>Armed</source>
        <translation>启用控制</translation>
    </message>
    <message>
        <source>Nothing on this panel moves the robot until it is armed (only while a port is open).
Keys while armed: W/S forward/back, A/D turn left/right, Q/E strafe (mecanum, omni).
Space or Esc stops and disarms.</source>
        <translation>启用控制之前，本面板上的任何操作都不会让机器人运动（仅在串口打开时可启用）。
启用后的按键：W/S 前进/后退，A/D 左转/右转，Q/E 横移（麦轮、全向轮）。
空格或 Esc：停止并取消启用。</translation>
    </message>
    <message>
        <source>Hold to drive</source>
        <translation>按住行驶</translation>
    </message>
    <message>
        <source>On: the robot moves only while a slider or a key is held, and stops when it is released or the window loses focus.
Off: the sliders and boxes keep their value and the command is re-sent until you stop it.</source>
        <translation>开：只有按住滑块或按键时机器人才运动，松开或窗口失去焦点时停止。
关：滑块和输入框保持当前值，指令持续重发，直到您手动停止。</translation>
    </message>
    <message>
        <source>Velocity</source>
        <translation>速度</translation>
    </message>
    <message>
        <source>X forward (m/s)</source>
        <translation>X 前进（m/s）</translation>
    </message>
    <message>
        <source>Y left (m/s)</source>
        <translation>Y 向左（m/s）</translation>
    </message>
    <message>
        <source>Z turn left (rad/s)</source>
        <translation>Z 左转（rad/s）</translation>
    </message>
    <message>
        <source>Sideways speed: only mecanum and omni chassis</source>
        <translation>横向速度：仅麦轮、全向轮底盘</translation>
    </message>
    <message>
        <source>Yaw rate, + = counter-clockwise seen from above. On an Ackermann chassis the firmware turns it into a steering angle.</source>
        <translation>偏航角速度，俯视逆时针为正。阿克曼底盘的固件会将其换算为转向角。</translation>
    </message>
    <message>
        <source>Limits</source>
        <translation>限幅</translation>
    </message>
    <message>
        <source>Max speed:</source>
        <translation>最大速度：</translation>
    </message>
    <message>
        <source>Max turn:</source>
        <translation>最大角速度：</translation>
    </message>
    <message>
        <source>Keys drive at:</source>
        <translation>按键速度：</translation>
    </message>
    <message>
        <source>Commands at:</source>
        <translation>指令频率：</translation>
    </message>
    <message>
        <source> Hz</source>
        <translation> Hz</translation>
    </message>
    <message>
        <source>How often the link re-sends the drive command while it is not zero (the command line&apos;s send --rate). Most firmware has no watchdog; 20 Hz is the vendor&apos;s ROS driver&apos;s pace.</source>
        <translation>速度指令非零时，链路重发它的频率（即命令行的 send --rate）。多数固件没有看门狗；20 Hz 与厂家 ROS 驱动的节奏相同。</translation>
    </message>
    <message>
        <source>9 zero bytes before each frame</source>
        <translation>每帧前加 9 个 00 字节</translation>
    </message>
    <message>
        <source>Sends nine 00 bytes before every drive and stop frame (send --preamble): a chassis that began listening mid-frame can lock onto a 7B inside a frame and stay out of step; nine bytes that are not 7B always put it back in step.</source>
        <translation>在每个速度帧和停止帧前发送 9 个 00 字节（即 send --preamble）：底盘若从帧中间开始接收，可能把帧内的 7B 当作帧头并一直错位；连续 9 个非 7B 字节总能让它重新对齐。</translation>
    </message>
    <message>
        <source> m/s</source>
        <translation> m/s</translation>
    </message>
    <message>
        <source> rad/s</source>
        <translation> rad/s</translation>
    </message>
    <message>
        <source> %</source>
        <translation> %</translation>
    </message>
    <message>
        <source>A held key drives at this share of the limits</source>
        <translation>按住按键时，以限幅的此百分比行驶</translation>
    </message>
    <message>
        <source>Keys while armed: W/S forward/back, A/D turn left/right, Q/E strafe (mecanum, omni). Space or Esc: stop.</source>
        <translation>启用后的按键：W/S 前进/后退，A/D 左转/右转，Q/E 横移（麦轮、全向轮）。空格或 Esc：停止。</translation>
    </message>
    <message>
        <source>Clamps X and Y from every input; the firmware itself clamps at 3.5 m/s</source>
        <translation>限制所有输入的 X、Y 速度；固件自身限幅为 3.5 m/s</translation>
    </message>
    <message>
        <source>Clamps Z from every input; the firmware itself clamps at 3.5 rad/s</source>
        <translation>限制所有输入的 Z 角速度；固件自身限幅为 3.5 rad/s</translation>
    </message>
    <message>
        <source>STOP  (Space / Esc)</source>
        <translation>停止（空格 / Esc）</translation>
    </message>
    <message>
        <source>Send zero now and disarm. Space and Esc do the same anywhere in the window.</source>
        <translation>立即发送零速度并取消启用。在窗口任意位置按空格或 Esc 效果相同。</translation>
    </message>
    <message>
        <source>no port open: nothing is sent</source>
        <translation>未打开串口：不发送任何数据</translation>
    </message>
    <message>
        <source>the chassis keeps the last frame the send pane sent: {values}. STOP sends zero</source>
        <translation>底盘仍在执行发送区发出的最后一帧：{values}。按“停止”发送零速</translation>
    </message>
    <message>
        <source>stopped</source>
        <translation>已停止</translation>
    </message>
    <message>
        <source>verifying: {what}</source>
        <translation>正在校验：{what}</translation>
    </message>
    <message>
        <source>streaming at {rate:g} Hz</source>
        <translation>正在以 {rate:g} Hz 持续发送</translation>
    </message>
    <message>
        <source>The exact 11-byte command frame (BCC and tail included) the link is sending</source>
        <translation>当前正在发送的完整 11 字节控制帧（含 BCC 和帧尾）</translation>
    </message>
    <message>
        <source>sending {bytes} every {ms:g} ms from the send pane</source>
        <translation>发送区正在每 {ms:g} ms 发送 {bytes}</translation>
    </message>
    <message>
        <source>sending the file {name} from the send pane: {percent:.0f} %</source>
        <translation>发送区正在发送文件 {name}：{percent:.0f} %</translation>
    </message>
    <message>
        <source>sending {bytes} from the send pane, byte by byte</source>
        <translation>发送区正在逐字节发送 {bytes}</translation>
    </message>
    <message>
        <source>Front wheels straight</source>
        <translation>前轮回正</translation>
    </message>
    <message>
        <source>left</source>
        <translation>左</translation>
    </message>
    <message>
        <source>right</source>
        <translation>右</translation>
    </message>
    <message>
        <source>Steering {angle:.1f}° {side}, turning radius {radius:.2f} m</source>
        <translation>向{side}转向 {angle:.1f}°，转弯半径 {radius:.2f} m</translation>
    </message>
    <message>
        <source>Beyond the {limit:.0f}° steering limit: the firmware clamps the wheels to {limit:.0f}°, a {radius:.2f} m radius, turning at {actual:.2f} rad/s instead of {asked:.2f}.</source>
        <translation>超出 {limit:.0f}° 转向极限：固件会把前轮限制在 {limit:.0f}°，转弯半径 {radius:.2f} m，实际角速度为 {actual:.2f} rad/s，而非 {asked:.2f}。</translation>
    </message>
    <message>
        <source>A turn without forward speed does nothing on an Ackermann chassis: it has no turning circle. Add some X.</source>
        <translation>阿克曼底盘没有前进速度时转向无效：无法原地转向。请给一些 X 速度。</translation>
    </message>
    <message>
        <source>Open a port to drive.</source>
        <translation>请先打开串口再控制。</translation>
    </message>
    <message>
        <source>The chassis reports flag_stop = {value}: its firmware holds the motors and it will not move whatever is sent. On C50X boards: the battery is below 20 V, the enable (e-stop) switch is off, or the power-on self-check failed; S-series boards also stop on a drive fault.</source>
        <translation>底盘报告 flag_stop = {value}：固件已锁住电机，无论发送什么指令都不会运动。C50X 控制板上的原因：电池电压低于 20 V、电机使能（急停）开关关闭，或上电自检失败；S 系列控制板遇到驱动故障时也会停止。</translation>
    </message>
    <message>
        <source>The chassis reports a sideways speed (vy = {value:.2f} m/s), which a {model} chassis cannot have: it is probably a mecanum or omni chassis. Pick its model above.</source>
        <translation>底盘上报了横向速度（vy = {value:.2f} m/s），而 {model} 底盘不可能有横向速度：它很可能是麦轮或全向轮底盘。请在上方选择正确的底盘类型。</translation>
    </message>
    <message>
        <source>The chassis turns on the spot (vz = {value:.2f} rad/s with no forward speed), which an Ackermann chassis cannot: pick its model above.</source>
        <translation>底盘在原地转动（vz = {value:.2f} rad/s，前进速度为零），阿克曼底盘做不到这一点：请在上方选择正确的底盘类型。</translation>
    </message>
    <message>
        <source>After power-on the chassis ignores commands for about 12 s and then drives itself forward briefly as a self-test. If it was just switched on, wait.</source>
        <translation>底盘上电后约 12 s 内会忽略指令，随后自行短暂前进一下作为自检。如果刚刚上电，请稍候。</translation>
    </message>
    <message>
        <source>flag_stop is 0 again: the motors are enabled.</source>
        <translation>flag_stop 已恢复为 0：电机已使能。</translation>
    </message>
</context>
<context>
    <name>ExportDialog</name>
    <message>
        <source>Export a capture</source>
        <translation>导出捕获文件</translation>
    </message>
    <message>
        <source>Another capture file…</source>
        <translation>其他捕获文件…</translation>
    </message>
    <message>
        <source>CSV (pandas, PlotJuggler, spreadsheets)</source>
        <translation>CSV（pandas、PlotJuggler、电子表格）</translation>
    </message>
    <message>
        <source>MCAP (Foxglove, PlotJuggler)</source>
        <translation>MCAP（用于 Foxglove、PlotJuggler）</translation>
    </message>
    <message>
        <source>pcap (Wireshark)</source>
        <translation>pcap（用于 Wireshark）</translation>
    </message>
    <message>
        <source>Browse…</source>
        <translation>浏览…</translation>
    </message>
    <message>
        <source>Capture:</source>
        <translation>捕获文件：</translation>
    </message>
    <message>
        <source>Format:</source>
        <translation>格式：</translation>
    </message>
    <message>
        <source>Save as:</source>
        <translation>保存为：</translation>
    </message>
    <message>
        <source>Export</source>
        <translation>导出</translation>
    </message>
    <message>
        <source>Export which capture?</source>
        <translation>导出哪个捕获文件？</translation>
    </message>
    <message>
        <source>Captures (*.wtcap);;All files (*)</source>
        <translation>捕获文件 (*.wtcap);;所有文件 (*)</translation>
    </message>
    <message>
        <source>CSV: one file per frame type that occurs, NAME.uplink.csv, NAME.command.csv …, one row per frame, the units in the column names.</source>
        <translation>CSV：出现的每种帧类型各一个文件（NAME.uplink.csv、NAME.command.csv 等），每帧一行，单位写在列名中。</translation>
    </message>
    <message>
        <source>MCAP needs the mcap package (the mcap extra).</source>
        <translation>MCAP 需要 mcap 软件包（mcap 附加依赖）。</translation>
    </message>
    <message>
        <source>pcap: one packet per read and write, serial link type 250 (Wireshark decodes it as serial TX/RX).</source>
        <translation>pcap：每次读取和写入各一个数据包，串口链路类型 250（Wireshark 将其解析为串口收发）。</translation>
    </message>
    <message>
        <source>CSV (*.csv)</source>
        <translation>CSV 文件 (*.csv)</translation>
    </message>
    <message>
        <source>MCAP (*.mcap)</source>
        <translation>MCAP 文件 (*.mcap)</translation>
    </message>
    <message>
        <source>pcap (*.pcap)</source>
        <translation>pcap 文件 (*.pcap)</translation>
    </message>
    <message>
        <source>Export to</source>
        <translation>导出到</translation>
    </message>
</context>
<context>
    <name>HealthBadges</name>
    <message>
        <source>Health</source>
        <translation>健康状态</translation>
    </message>
    <message>
        <source>Setup:</source>
        <translation>场景：</translation>
    </message>
    <message>
        <source>Bench: no motion</source>
        <translation>台架：不运动</translation>
    </message>
    <message>
        <source>Stand: wheels off the ground</source>
        <translation>支架：车轮架空</translation>
    </message>
    <message>
        <source>Floor: room to move</source>
        <translation>地面：有活动空间</translation>
    </message>
    <message>
        <source>Where the chassis is: the checks that need the floor are not judged on a stand, where the wheels turn and the body does not.</source>
        <translation>底盘所在的场景：需要地面的检查在支架上不做判断，因为那时车轮在转而车身不动。</translation>
    </message>
    <message>
        <source>The verify checks that need no motion script, on the last %1 s of telemetry; hover a badge for its value and why.</source>
        <translation>verify 中无需运动脚本的检查项，基于最近 %1 秒的遥测数据；悬停徽标可查看数值和原因。</translation>
    </message>
    <message>
        <source>No data: the port is not open.</source>
        <translation>无数据：串口未打开。</translation>
    </message>
    <message>
        <source>No data: no status frame yet.</source>
        <translation>无数据：还没有收到状态帧。</translation>
    </message>
    <message>
        <source>No data: no status frame for %1 s.</source>
        <translation>无数据：已有 %1 秒没有收到状态帧。</translation>
    </message>
    <message>
        <source>%1: %2</source>
        <translation>%1：%2</translation>
    </message>
    <message>
        <source>pass</source>
        <translation>通过</translation>
    </message>
    <message>
        <source>warning</source>
        <translation>警告</translation>
    </message>
    <message>
        <source>fail</source>
        <translation>失败</translation>
    </message>
    <message>
        <source>not judged</source>
        <translation>未判断</translation>
    </message>
    <message>
        <source>information</source>
        <translation>信息</translation>
    </message>
    <message>
        <source>%1 — value %2, limit %3</source>
        <translation>%1 — 数值 %2，限值 %3</translation>
    </message>
</context>
<context>
    <name>HexLogView</name>
    <message>
        <source>Show the newest line and follow again (End)</source>
        <translation>显示最新一行并重新跟随（End 键）</translation>
    </message>
    <message numerus="yes">
        <source>↓ %n new line(s)</source>
        <translation>
            <numerusform>↓ %n 行新数据</numerusform>
        </translation>
    </message>
    <message>
        <source>↓ Newest line</source>
        <translation>↓ 最新一行</translation>
    </message>
    <message>
        <source>⚠ this line could not be drawn (the log file has the details)</source>
        <translation>⚠ 这一行无法显示（详情见日志文件）</translation>
    </message>
</context>
<context>
    <name>LineSettingsPopup</name>
    <message>
        <source>Data bits:</source>
        <translation>数据位：</translation>
    </message>
    <message>
        <source>Parity:</source>
        <translation>奇偶校验：</translation>
    </message>
    <message>
        <source>Stop bits:</source>
        <translation>停止位：</translation>
    </message>
    <message>
        <source>Flow control:</source>
        <translation>流控：</translation>
    </message>
    <message>
        <source>Modem lines:</source>
        <translation>控制线：</translation>
    </message>
    <message>
        <source>On open:</source>
        <translation>打开时：</translation>
    </message>
    <message>
        <source>None</source>
        <translation>无</translation>
    </message>
    <message>
        <source>Even</source>
        <translation>偶校验</translation>
    </message>
    <message>
        <source>Odd</source>
        <translation>奇校验</translation>
    </message>
    <message>
        <source>Mark</source>
        <translation>标记校验（恒为 1）</translation>
    </message>
    <message>
        <source>Space</source>
        <translation>空格校验（恒为 0）</translation>
    </message>
    <message>
        <source>Hardware (RTS/CTS)</source>
        <translation>硬件（RTS/CTS）</translation>
    </message>
    <message>
        <source>Software (XON/XOFF)</source>
        <translation>软件（XON/XOFF）</translation>
    </message>
    <message>
        <source>On WHEELTEC boards with one-click flashing, DTR and RTS are wired to reset and boot the microcontroller. They are set when the port opens (DTR on, RTS off, as the vendor&apos;s ROS driver holds them) and changed only when you change them here.</source>
        <translation>在支持一键烧录的 WHEELTEC 控制板上，DTR 和 RTS 接到单片机的复位和启动引脚。打开串口时会设置这两条线（DTR 开、RTS 关，与厂家 ROS 驱动的设置一致），之后只有在此处修改时才会改变。</translation>
    </message>
    <message>
        <source>No reset for chassis adapters (automatic)</source>
        <translation>底盘串口芯片不复位（自动）</translation>
    </message>
    <message>
        <source>Open without a reset (hold DTR/RTS)</source>
        <translation>打开时不复位（保持 DTR/RTS）</translation>
    </message>
    <message>
        <source>Let the system reset the board</source>
        <translation>由系统复位主板</translation>
    </message>
    <message>
        <source>Opening a port makes the system raise DTR and RTS, and closing it drops them: that restarts a board wired for one-click flashing, which then ignores commands for about 10 s. Without a reset, DTR and RTS are set to the state above right after the open, before anything else, and stay so when the port closes. Automatic: without a reset for the USB bridges WHEELTEC boards carry. The status bar says when the chassis restarted anyway.</source>
        <translation>打开串口时系统会拉高 DTR 和 RTS，关闭时又会拉低：带一键下载电路的主板会因此重启，之后约 10 秒内忽略所有命令。选择不复位时，DTR 和 RTS 在打开后立即（先于其他任何设置）设为上面的状态，关闭串口后也保持不变。自动：对 WHEELTEC 主板所用的 USB 串口芯片不复位。若底盘仍然重启，状态栏会提示。</translation>
    </message>
    <message>
        <source>DTR on</source>
        <translation>DTR 开</translation>
    </message>
    <message>
        <source>RTS on</source>
        <translation>RTS 开</translation>
    </message>
    <message>
        <source>Data bits, parity, stop bits and flow control apply the next time the port opens. DTR and RTS change at once while it is open.</source>
        <translation>数据位、奇偶校验、停止位和流控在下次打开串口时生效；串口打开期间，DTR 和 RTS 的修改立即生效。</translation>
    </message>
    <message>
        <source>Defaults (8N1, DTR on, RTS off)</source>
        <translation>恢复默认（8N1，DTR 开，RTS 关）</translation>
    </message>
    <message>
        <source>no flow control</source>
        <translation>无流控</translation>
    </message>
    <message>
        <source>DTR off</source>
        <translation>DTR 关</translation>
    </message>
    <message>
        <source>RTS off</source>
        <translation>RTS 关</translation>
    </message>
</context>
<context>
    <name>LinkQuality</name>
    <message>
        <source>Link quality</source>
        <translation>链路质量</translation>
    </message>
    <message>
        <source>Frames/s</source>
        <translation>帧/秒</translation>
    </message>
    <message>
        <source>Arrival jitter</source>
        <translation>到达抖动</translation>
    </message>
    <message>
        <source>Bad checksums</source>
        <translation>校验错误</translation>
    </message>
    <message>
        <source>Stray bytes</source>
        <translation>杂散字节</translation>
    </message>
    <message>
        <source>Gaps</source>
        <translation>中断</translation>
    </message>
    <message>
        <source>Last frame</source>
        <translation>上一帧</translation>
    </message>
    <message>
        <source>Frames counted over the last second. The clock is the pace the chassis keeps: a straight line fitted to the arrival times of the recent frames, so a late or early read does not move it (20.00 Hz is the firmware&apos;s 50 ms timer).</source>
        <translation>最近一秒内收到的帧数。时钟是底盘自身保持的帧率：对最近各帧的到达时间拟合一条直线得出，读取早一点或晚一点都不会改变它（20.00 Hz 即固件的 50 ms 定时器）。</translation>
    </message>
    <message>
        <source>How far frame arrivals stray from a steady clock fitted to them, measured on this computer: a frame waits in the serial buffer until it is read, so the read interval limits the resolution.</source>
        <translation>各帧到达时刻偏离拟合出的稳定时钟的程度，在本机上测量：帧在串口缓冲区中要等到被读取，因此读取间隔限制了测量分辨率。</translation>
    </message>
    <message>
        <source> (clock %1 Hz)</source>
        <translation>（时钟 %1 Hz）</translation>
    </message>
    <message>
        <source>%1 B</source>
        <translation>%1 B</translation>
    </message>
    <message>
        <source>none yet</source>
        <translation>尚无</translation>
    </message>
    <message>
        <source>%1 s ago</source>
        <translation>%1 s 前</translation>
    </message>
</context>
<context>
    <name>LiveReadout</name>
    <message>
        <source>Live values</source>
        <translation>实时数值</translation>
    </message>
    <message>
        <source>Velocity</source>
        <translation>速度</translation>
    </message>
    <message>
        <source>Accel (m/s²)</source>
        <translation>加速度（m/s²）</translation>
    </message>
    <message>
        <source>Gyro (rad/s)</source>
        <translation>角速度（rad/s）</translation>
    </message>
    <message>
        <source>Battery</source>
        <translation>电池</translation>
    </message>
    <message>
        <source>vx and vy in m/s, vz (yaw rate) in rad/s</source>
        <translation>vx、vy 单位 m/s，vz（偏航角速度）单位 rad/s</translation>
    </message>
    <message>
        <source>no status frame yet</source>
        <translation>尚未收到状态帧</translation>
    </message>
    <message>
        <source>stale: the newest status frame is %1 s old</source>
        <translation>已过期：最新状态帧是 %1 s 前的</translation>
    </message>
    <message>
        <source>live: the newest status frame is %1 s old</source>
        <translation>实时：最新状态帧是 %1 s 前的</translation>
    </message>
</context>
<context>
    <name>MacroDialog</name>
    <message>
        <source>WHEELTEC frame (auto BCC)</source>
        <translation>WHEELTEC 帧（自动 BCC）</translation>
    </message>
    <message>
        <source>Raw hex</source>
        <translation>十六进制</translation>
    </message>
    <message>
        <source>Text</source>
        <translation>文本</translation>
    </message>
    <message>
        <source> ms</source>
        <translation> ms</translation>
    </message>
    <message>
        <source>no: once per click</source>
        <translation>否：每次点击发送一次</translation>
    </message>
    <message>
        <source>Sent again at this interval from a click until you click it again, STOP, Space or Esc</source>
        <translation>点击后按此间隔反复发送，直到再次点击、按“停止”、空格或 Esc</translation>
    </message>
    <message>
        <source>Name:</source>
        <translation>名称：</translation>
    </message>
    <message>
        <source>Sends:</source>
        <translation>发送：</translation>
    </message>
    <message>
        <source>Bytes:</source>
        <translation>字节：</translation>
    </message>
    <message>
        <source>Repeat every:</source>
        <translation>重复间隔：</translation>
    </message>
</context>
<context>
    <name>Macros</name>
    <message>
        <source>A macro needs a name.</source>
        <translation>宏需要一个名称。</translation>
    </message>
    <message>
        <source>A macro&apos;s name is one line of at most {n} characters.</source>
        <translation>宏名称须为一行，最多 {n} 个字符。</translation>
    </message>
    <message>
        <source>A macro repeats every {low} to {high} ms (0: once).</source>
        <translation>宏的重复间隔为 {low} 到 {high} ms（0：只发一次）。</translation>
    </message>
    <message>
        <source>nothing to send</source>
        <translation>没有要发送的内容</translation>
    </message>
    <message>
        <source>A macro named &apos;{name}&apos; exists already.</source>
        <translation>已有名为“{name}”的宏。</translation>
    </message>
    <message>
        <source>There is no macro named &apos;{name}&apos;.</source>
        <translation>没有名为“{name}”的宏。</translation>
    </message>
</context>
<context>
    <name>MainWindow</name>
    <message>
        <source>WHEELTEC Serial Assistant</source>
        <translation>WHEELTEC 底盘调试助手</translation>
    </message>
    <message>
        <source>No port</source>
        <translation>未打开端口</translation>
    </message>
    <message>
        <source>Close this port (zero is sent first)</source>
        <translation>关闭此端口（先发送零速）</translation>
    </message>
    <message>
        <source>Driving: %1</source>
        <translation>遥控中：%1</translation>
    </message>
    <message>
        <source>No other port</source>
        <translation>不属于其他端口（独立底盘）</translation>
    </message>
    <message>
        <source>Drive</source>
        <translation>遥控</translation>
    </message>
    <message>
        <source>&amp;File</source>
        <translation>文件(&amp;F)</translation>
    </message>
    <message>
        <source>&amp;Quit</source>
        <translation>退出(&amp;Q)</translation>
    </message>
    <message>
        <source>Open &amp;another port…</source>
        <translation>再打开一个端口(&amp;A)…</translation>
    </message>
    <message>
        <source>Open another port beside this one, in a tab of its own; STOP, Space and Esc stop every port</source>
        <translation>在独立的标签页中再打开一个端口；STOP、空格和 Esc 会停止所有端口</translation>
    </message>
    <message>
        <source>Second &amp;port of</source>
        <translation>作为第二端口属于(&amp;P)</translation>
    </message>
    <message>
        <source>This port is another tab&apos;s chassis&apos;s second port (USART1 beside USART3): its 0x7C frames show with that chassis</source>
        <translation>此端口是另一个标签页中底盘的第二个串口（USART3 旁的 USART1）：它的 0x7C 帧显示在那台底盘上</translation>
    </message>
    <message>
        <source>&amp;View</source>
        <translation>视图(&amp;V)</translation>
    </message>
    <message>
        <source>&amp;Language</source>
        <translation>语言(&amp;L)</translation>
    </message>
    <message>
        <source>&amp;Tools</source>
        <translation>工具(&amp;T)</translation>
    </message>
    <message>
        <source>&amp;Verify chassis…</source>
        <translation>校验底盘(&amp;V)…</translation>
    </message>
    <message>
        <source>&amp;Help</source>
        <translation>帮助(&amp;H)</translation>
    </message>
    <message>
        <source>&amp;About</source>
        <translation>关于(&amp;A)</translation>
    </message>
    <message>
        <source>Why is there no &amp;port?</source>
        <translation>为什么没有串口(&amp;P)？</translation>
    </message>
    <message>
        <source>About</source>
        <translation>关于</translation>
    </message>
    <message>
        <source>&lt;b&gt;WHEELTEC Serial Assistant&lt;/b&gt; {version}&lt;br&gt;Decodes, drives and plots WHEELTEC robot chassis over their serial port.</source>
        <translation>&lt;b&gt;WHEELTEC 底盘调试助手&lt;/b&gt; {version}&lt;br&gt;通过串口解析、控制 WHEELTEC 机器人底盘，并绘制其数据波形。</translation>
    </message>
    <message>
        <source>%1 frames/s</source>
        <translation>%1 帧/秒</translation>
    </message>
    <message>
        <source>%1 B/s</source>
        <translation>%1 B/s</translation>
    </message>
    <message>
        <source>bad BCC: %1</source>
        <translation>BCC 错误：%1</translation>
    </message>
    <message>
        <source>stray: %1 B</source>
        <translation>杂散：%1 B</translation>
    </message>
    <message>
        <source>no frame yet</source>
        <translation>尚未收到帧</translation>
    </message>
    <message>
        <source>last frame %1 s ago</source>
        <translation>上一帧：%1 s 前</translation>
    </message>
    <message>
        <source>sent: %1</source>
        <translation>已发送：%1</translation>
    </message>
</context>
<context>
    <name>ModesPanel</name>
    <message>
        <source>Auto-recharge</source>
        <translation>自动回充</translation>
    </message>
    <message>
        <source>Off (mode 0)</source>
        <translation>关闭（模式 0）</translation>
    </message>
    <message>
        <source>Mode 1</source>
        <translation>模式 1</translation>
    </message>
    <message>
        <source>Mode 2</source>
        <translation>模式 2</translation>
    </message>
    <message>
        <source>Plain velocity frames: the chassis drives what it is sent, and leaves recharge mode.</source>
        <translation>普通速度帧：底盘按收到的速度行驶，并退出回充模式。</translation>
    </message>
    <message>
        <source>The drive panel&apos;s speeds still drive until the dock&apos;s infrared is seen; then the chassis docks by itself.</source>
        <translation>在看到充电桩的红外信号之前，驾驶面板的速度仍然有效；之后底盘自行对接。</translation>
    </message>
    <message>
        <source>The speeds sent are ignored: the chassis waits, and docks once it sees the dock&apos;s infrared.</source>
        <translation>发送的速度被忽略：底盘原地等待，看到充电桩的红外信号后自行对接。</translation>
    </message>
    <message>
        <source>While it is on, every frame the window streams keeps the mode, zeros included. Stop also cancels docking: STOP, Space, Esc, closing the port or the window send a plain mode-0 zero, which stops motion and ends recharge.</source>
        <translation>开启期间，窗口连续发送的每一帧（包括零速帧）都保持该模式。停止也会取消对接：STOP、空格、Esc、关闭串口或窗口都会发送普通的模式 0 零速帧，既停止运动，也结束回充。</translation>
    </message>
    <message>
        <source>Charger (the newest 0x7C frame)</source>
        <translation>充电装置（最新的 0x7C 帧）</translation>
    </message>
    <message>
        <source>Docking speeds (mode 3)</source>
        <translation>对接速度（模式 3）</translation>
    </message>
    <message>
        <source>The speeds the chassis docks at once it sees the dock. Setting them moves nothing and leaves recharge as it is.</source>
        <translation>底盘看到充电桩后对接时使用的速度。设置它们不会使底盘移动，也不改变回充状态。</translation>
    </message>
    <message>
        <source>Send</source>
        <translation>发送</translation>
    </message>
    <message>
        <source>This chassis is an S-series (lights, buzzer, watchdog); shown by itself when 0xFA frames come</source>
        <translation>此底盘为 S 系列（灯光、蜂鸣器、看门狗）；收到 0xFA 帧时会自动显示</translation>
    </message>
    <message>
        <source>S-series</source>
        <translation>S 系列</translation>
    </message>
    <message>
        <source>Lights colour...</source>
        <translation>灯光颜色…</translation>
    </message>
    <message>
        <source>Back to default</source>
        <translation>恢复默认</translation>
    </message>
    <message>
        <source>Toggle buzzer</source>
        <translation>切换蜂鸣器</translation>
    </message>
    <message>
        <source>Mode 0x0F, byte 2 = 0xF0: a debug feature of the firmware. Each press toggles it.</source>
        <translation>模式 0x0F，第 2 字节 = 0xF0：固件的调试功能。每按一次切换一次。</translation>
    </message>
    <message>
        <source>Watchdog off (flag byte 2 = 1 in every frame)</source>
        <translation>关闭看门狗（每帧的标志字节 2 = 1）</translation>
    </message>
    <message>
        <source>The S-series stops by itself when no command came for 1 s. A non-zero flag byte turns that watchdog off: the robot then keeps the last command for ever, and only the window&apos;s own zeros stop it.</source>
        <translation>S 系列在 1 秒内没有收到指令时会自行停止。非零的标志字节会关闭该看门狗：机器人将一直执行最后一条指令，只有本窗口发送的零速帧才能让它停下。</translation>
    </message>
    <message>
        <source>Lights colour</source>
        <translation>灯光颜色</translation>
    </message>
    <message>
        <source>Sent: %1</source>
        <translation>已发送：%1</translation>
    </message>
    <message>
        <source>Off</source>
        <translation>关闭</translation>
    </message>
    <message>
        <source>Mode %1 requested, not confirmed yet (waiting for byte 5 of a 0x7C frame)</source>
        <translation>已请求模式 %1，尚未确认（等待 0x7C 帧的第 5 字节）</translation>
    </message>
    <message>
        <source>On, mode %1: confirmed by the chassis (0x7C byte 5 = 1)</source>
        <translation>已开启，模式 %1：底盘已确认（0x7C 第 5 字节 = 1）</translation>
    </message>
    <message>
        <source>Mode %1 dropped by the chassis: %2</source>
        <translation>模式 %1 被底盘取消：%2</translation>
    </message>
    <message>
        <source>Turned off; the chassis has not confirmed it yet</source>
        <translation>已关闭；底盘尚未确认</translation>
    </message>
    <message>
        <source>On: the chassis says so (0x7C byte 5 = 1), though this window did not ask</source>
        <translation>已开启：底盘如此报告（0x7C 第 5 字节 = 1），但并非本窗口请求</translation>
    </message>
    <message>
        <source>no 0x7C frames: no charger board</source>
        <translation>没有 0x7C 帧：未安装充电板</translation>
    </message>
    <message>
        <source>0x7C byte 5 stayed 0, the chassis did not take it</source>
        <translation>0x7C 第 5 字节一直为 0，底盘没有接受</translation>
    </message>
    <message>
        <source>it turned recharge off by itself (the charger quiet for over 1 s?)</source>
        <translation>底盘自行关闭了回充（充电板静默超过 1 秒？）</translation>
    </message>
    <message>
        <source>its 0x7C frames stopped coming</source>
        <translation>它的 0x7C 帧不再到来</translation>
    </message>
    <message>
        <source>State: %1</source>
        <translation>状态：%1</translation>
    </message>
    <message>
        <source>yes</source>
        <translation>是</translation>
    </message>
    <message>
        <source>no</source>
        <translation>否</translation>
    </message>
    <message>
        <source>on</source>
        <translation>开启</translation>
    </message>
    <message>
        <source>off</source>
        <translation>关闭</translation>
    </message>
</context>
<context>
    <name>OdometryView</name>
    <message>
        <source>Reset</source>
        <translation>重置</translation>
    </message>
    <message>
        <source>Put the robot back at the origin and clear the path</source>
        <translation>将机器人放回原点并清除轨迹</translation>
    </message>
    <message>
        <source>y (m, left)</source>
        <translation>y（m，向左）</translation>
    </message>
    <message>
        <source>x (m, forward at the start)</source>
        <translation>x（m，起始时的前方）</translation>
    </message>
    <message>
        <source>x %1 m   y %2 m   θ %3°   distance %4 m</source>
        <translation>x %1 m   y %2 m   θ %3°   里程 %4 m</translation>
    </message>
</context>
<context>
    <name>PlotsPanel</name>
    <message>
        <source>Velocity</source>
        <translation>速度</translation>
    </message>
    <message>
        <source>Acceleration</source>
        <translation>加速度</translation>
    </message>
    <message>
        <source>Angular rate</source>
        <translation>角速度</translation>
    </message>
    <message>
        <source>Battery</source>
        <translation>电池电压</translation>
    </message>
    <message>
        <source>%1 (command)</source>
        <translation>%1（指令）</translation>
    </message>
    <message>
        <source>Window:</source>
        <translation>时间窗口：</translation>
    </message>
    <message>
        <source>%1 min</source>
        <translation>%1 min</translation>
    </message>
    <message>
        <source>%1 s</source>
        <translation>%1 s</translation>
    </message>
    <message>
        <source>Resume</source>
        <translation>继续</translation>
    </message>
    <message>
        <source>Pause</source>
        <translation>暂停</translation>
    </message>
    <message>
        <source>Freeze the plots; data is still recorded</source>
        <translation>冻结波形；数据仍在记录</translation>
    </message>
    <message>
        <source>Export PNG</source>
        <translation>导出 PNG</translation>
    </message>
    <message>
        <source>Time (s before the newest sample)</source>
        <translation>时间（s，相对最新样本）</translation>
    </message>
    <message>
        <source>(right axis)</source>
        <translation>（右侧坐标轴）</translation>
    </message>
    <message>
        <source>command</source>
        <translation>指令</translation>
    </message>
    <message>
        <source>cursor: %1 s</source>
        <translation>光标：%1 s</translation>
    </message>
    <message>
        <source>Export plot as PNG</source>
        <translation>将波形导出为 PNG</translation>
    </message>
    <message>
        <source>PNG images (*.png)</source>
        <translation>PNG 图像 (*.png)</translation>
    </message>
</context>
<context>
    <name>PortBar</name>
    <message>
        <source>the baud rate must be a positive whole number, got {text!r}</source>
        <translation>波特率必须是正整数，当前输入为 {text!r}</translation>
    </message>
    <message>
        <source>Closed</source>
        <translation>已关闭</translation>
    </message>
    <message>
        <source>Open failed</source>
        <translation>打开失败</translation>
    </message>
    <message>
        <source>Opening…</source>
        <translation>正在打开…</translation>
    </message>
    <message>
        <source>Open</source>
        <translation>打开</translation>
    </message>
    <message>
        <source>Lost</source>
        <translation>连接丢失</translation>
    </message>
    <message>
        <source>Open</source>
        <comment>link state</comment>
        <translation>已打开</translation>
    </message>
    <message>
        <source>Reconnecting…</source>
        <translation>正在重连…</translation>
    </message>
    <message>
        <source>{reason} on {device}</source>
        <translation>{device}：{reason}</translation>
    </message>
    <message>
        <source>Replay: %1</source>
        <translation>回放：%1</translation>
    </message>
    <message>
        <source>Close</source>
        <translation>关闭</translation>
    </message>
    <message>
        <source>&amp;Port:</source>
        <translation>串口(&amp;P)：</translation>
    </message>
    <message>
        <source>port, e.g. COM7 or /dev/ttyUSB0</source>
        <translation>串口，例如 COM7 或 /dev/ttyUSB0</translation>
    </message>
    <message>
        <source>&amp;Baud:</source>
        <translation>波特率(&amp;B)：</translation>
    </message>
    <message>
        <source>Settings…</source>
        <translation>设置…</translation>
    </message>
    <message>
        <source>Auto-reconnect</source>
        <translation>自动重连</translation>
    </message>
    <message>
        <source>When the port goes away (cable pulled, board reset), wait for the same USB adapter to come back, even under a new name, and reopen it. Applies the next time the port opens.</source>
        <translation>串口断开时（拔掉数据线、控制板复位），等待同一个 USB 转串口适配器重新出现（即使设备名变了）并重新打开。下次打开串口时生效。</translation>
    </message>
    <message>
        <source>★ {device} → {target} (WHEELTEC controller)</source>
        <translation>★ {device} → {target}（WHEELTEC 控制器）</translation>
    </message>
    <message>
        <source>★ {device} (WHEELTEC controller)</source>
        <translation>★ {device}（WHEELTEC 控制器）</translation>
    </message>
    <message>
        <source>★ {device} — {adapter} (likely chassis)</source>
        <translation>★ {device} — {adapter}（可能是底盘）</translation>
    </message>
    <message>
        <source>{device} — {description}</source>
        <translation>{device} — {description}</translation>
    </message>
    <message>
        <source>link to {target} (the vendor&apos;s udev rule)</source>
        <translation>指向 {target} 的链接（厂家的 udev 规则）</translation>
    </message>
    <message>
        <source>USB {vid:04x}:{pid:04x}</source>
        <translation>USB {vid:04x}:{pid:04x}</translation>
    </message>
    <message>
        <source>, serial {serial}</source>
        <translation>，序列号 {serial}</translation>
    </message>
    <message>
        <source>, at {location}</source>
        <translation>，位置 {location}</translation>
    </message>
    <message>
        <source>{adapter} is a USB-serial bridge WHEELTEC boards carry</source>
        <translation>{adapter} 是 WHEELTEC 控制板所用的 USB 转串口芯片</translation>
    </message>
    <message>
        <source>Simulated chassis ({model})</source>
        <translation>模拟底盘（{model}）</translation>
    </message>
    <message>
        <source>differential drive</source>
        <translation>差速</translation>
    </message>
    <message>
        <source>Ackermann steering</source>
        <translation>阿克曼</translation>
    </message>
    <message>
        <source>mecanum wheels</source>
        <translation>麦轮</translation>
    </message>
    <message>
        <source>three omni wheels</source>
        <translation>三轮全向</translation>
    </message>
    <message>
        <source>four-wheel drive</source>
        <translation>四驱</translation>
    </message>
    <message>
        <source>{url}: a {kind} chassis simulated in this program; no robot needed. Parameters can be typed, e.g. {url}?rate=50</source>
        <translation>{url}：由本程序模拟的{kind}底盘，无需真实机器人。可在后面加参数，例如 {url}?rate=50</translation>
    </message>
    <message>
        <source>Pick a port, or type a device path or URL: COM7, /dev/ttyACM0, socket://127.0.0.1:5000, loop://, sim://mec?rate=50. Enter opens it.</source>
        <translation>选择串口，或输入设备路径或 URL：COM7、/dev/ttyACM0、socket://127.0.0.1:5000、loop://、sim://mec?rate=50。按回车键打开。</translation>
    </message>
    <message>
        <source>{text!r} is not a baud rate: type a positive whole number, e.g. 115200</source>
        <translation>{text!r} 不是有效的波特率：请输入正整数，例如 115200</translation>
    </message>
    <message>
        <source>Baud rate: WHEELTEC chassis use 115200; some boards 921600. Type any other rate.</source>
        <translation>波特率：WHEELTEC 底盘使用 115200，部分控制板为 921600。也可输入其他波特率。</translation>
    </message>
    <message>
        <source>Not a baud rate: type a positive whole number, e.g. 115200</source>
        <translation>不是有效的波特率：请输入正整数，例如 115200</translation>
    </message>
    <message>
        <source>Line settings: {summary}. Data bits, parity, stop bits and flow control apply the next time the port opens.</source>
        <translation>串口参数：{summary}。数据位、奇偶校验、停止位和流控在下次打开串口时生效。</translation>
    </message>
    <message>
        <source>Close the port (the chassis is sent zero velocity first)</source>
        <translation>关闭串口（先向底盘发送零速度）</translation>
    </message>
    <message>
        <source>Open the port</source>
        <translation>打开串口</translation>
    </message>
    <message>
        <source>Fix the baud rate first</source>
        <translation>请先修正波特率</translation>
    </message>
</context>
<context>
    <name>PortPage</name>
    <message>
        <source>No port</source>
        <translation>未打开端口</translation>
    </message>
    <message>
        <source>lost</source>
        <translation>已断开</translation>
    </message>
    <message>
        <source>Traffic</source>
        <translation>数据收发</translation>
    </message>
    <message>
        <source>Plots</source>
        <translation>波形</translation>
    </message>
    <message>
        <source>Path</source>
        <translation>轨迹</translation>
    </message>
    <message>
        <source>Modes</source>
        <translation>模式</translation>
    </message>
</context>
<context>
    <name>Profiles</name>
    <message>
        <source>A session needs a name.</source>
        <translation>会话需要一个名称。</translation>
    </message>
    <message>
        <source>A session&apos;s name is at most {n} characters.</source>
        <translation>会话名称最多 {n} 个字符。</translation>
    </message>
    <message>
        <source>A session&apos;s name cannot hold control characters.</source>
        <translation>会话名称不能包含控制字符。</translation>
    </message>
    <message>
        <source>no session named &apos;{name}&apos; (saved: {saved})</source>
        <translation>没有名为“{name}”的会话（已保存：{saved}）</translation>
    </message>
    <message>
        <source>A session named &apos;{name}&apos; exists already.</source>
        <translation>已有名为“{name}”的会话。</translation>
    </message>
</context>
<context>
    <name>ReceivePane</name>
    <message>
        <source>Resume</source>
        <translation>继续</translation>
    </message>
    <message>
        <source>Pause</source>
        <translation>暂停</translation>
    </message>
    <message>
        <source>Pause the display; traffic is still counted and kept</source>
        <translation>暂停显示；数据仍会计数并保留</translation>
    </message>
    <message>
        <source>Clear</source>
        <translation>清空</translation>
    </message>
    <message>
        <source>Copy</source>
        <translation>复制</translation>
    </message>
    <message>
        <source>Copy the selected lines as text (Ctrl+C)</source>
        <translation>将选中的行复制为文本（Ctrl+C）</translation>
    </message>
    <message>
        <source>Timestamps</source>
        <translation>时间戳</translation>
    </message>
    <message>
        <source>Follow</source>
        <translation>自动滚动</translation>
    </message>
    <message>
        <source>Keep the newest line in view; scrolling up stops following, End or the ↓ button takes it back</source>
        <translation>让最新一行始终可见；向上滚动即停止跟随，按 End 键或 ↓ 按钮恢复</translation>
    </message>
    <message>
        <source>Fields</source>
        <translation>字段</translation>
    </message>
    <message>
        <source>Which values a frame&apos;s line shows after its bytes (the decoded table has them all)</source>
        <translation>每帧一行中字节之后显示哪些数值（解码表中有全部字段）</translation>
    </message>
    <message>
        <source>Show the newest</source>
        <translation>显示最新</translation>
    </message>
    <message>
        <source>Show the newest frame here again, live</source>
        <translation>在此重新实时显示最新一帧</translation>
    </message>
    <message>
        <source>WHEELTEC frames</source>
        <translation>WHEELTEC 帧</translation>
    </message>
    <message>
        <source>Text (UTF-8)</source>
        <translation>文本（UTF-8）</translation>
    </message>
    <message>
        <source>Text (GBK)</source>
        <translation>文本（GBK）</translation>
    </message>
    <message>
        <source>✗ BCC 0x{actual:02X}, expected 0x{expected:02X}</source>
        <translation>✗ BCC 0x{actual:02X}，应为 0x{expected:02X}</translation>
    </message>
    <message>
        <source>link lost for {seconds} s</source>
        <translation>连接中断 {seconds} s</translation>
    </message>
    <message>
        <source>Field</source>
        <translation>字段</translation>
    </message>
    <message>
        <source>Bytes</source>
        <translation>字节</translation>
    </message>
    <message>
        <source>Raw</source>
        <translation>原始值</translation>
    </message>
    <message>
        <source>Value</source>
        <translation>数值</translation>
    </message>
    <message>
        <source>Meaning</source>
        <translation>含义</translation>
    </message>
    <message numerus="yes">
        <source>Paused: %n new line(s) waiting</source>
        <translation>
            <numerusform>已暂停：%n 行新数据待显示</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>%n line(s) fell out of the scrollback while paused</source>
        <translation>
            <numerusform>暂停期间有 %n 行超出滚动缓冲区，已丢弃</numerusform>
        </translation>
    </message>
    <message>
        <source>stray byte {offset}: 0x{value:02X} &apos;{char}&apos; (belongs to no frame)</source>
        <translation>杂散字节 {offset}：0x{value:02X} &apos;{char}&apos;（不属于任何帧）</translation>
    </message>
    <message>
        <source>stray bytes</source>
        <translation>杂散字节</translation>
    </message>
    <message>
        <source>sent bytes</source>
        <translation>发送的字节</translation>
    </message>
    <message>
        <source>gap</source>
        <translation>中断</translation>
    </message>
    <message>
        <source>bad frame</source>
        <translation>错误帧</translation>
    </message>
    <message>
        <source>Newest frame, live: waiting for a frame</source>
        <translation>最新帧（实时）：等待数据帧</translation>
    </message>
    <message>
        <source>{time}, TX byte {offset}</source>
        <translation>{time}，发送的第 {offset} 字节</translation>
    </message>
    <message>
        <source>{time}, RX byte {offset}</source>
        <translation>{time}，收到的第 {offset} 字节</translation>
    </message>
    <message>
        <source>from an earlier connection</source>
        <translation>来自之前的连接</translation>
    </message>
    <message>
        <source>the port is closed</source>
        <translation>串口已关闭</translation>
    </message>
    <message>
        <source>the link is lost</source>
        <translation>连接已中断</translation>
    </message>
    <message>
        <source>Selected line: {where}</source>
        <translation>选中的行：{where}</translation>
    </message>
    <message>
        <source>Last frame: {where}</source>
        <translation>最后一帧：{where}</translation>
    </message>
    <message>
        <source>Newest frame, live</source>
        <translation>最新帧（实时）</translation>
    </message>
</context>
<context>
    <name>RecordBar</name>
    <message>
        <source>marker note</source>
        <translation>标记备注</translation>
    </message>
    <message>
        <source>The note the next marker carries (Enter or Ctrl+M writes it); left empty, the marker is numbered</source>
        <translation>下一个标记附带的备注（按 Enter 或 Ctrl+M 写入）；留空则按序号命名</translation>
    </message>
    <message>
        <source>Marker</source>
        <translation>标记</translation>
    </message>
    <message>
        <source>Write a marker at this moment into the recording and the black box (Ctrl+M)</source>
        <translation>在此刻向录制文件和黑匣子写入一个标记（Ctrl+M）</translation>
    </message>
    <message>
        <source>● Record</source>
        <translation>● 录制</translation>
    </message>
</context>
<context>
    <name>SendPane</name>
    <message>
        <source>Open a port first.</source>
        <translation>请先打开串口。</translation>
    </message>
    <message>
        <source>WHEELTEC frame (auto BCC)</source>
        <translation>WHEELTEC 帧（自动 BCC）</translation>
    </message>
    <message>
        <source>Raw hex</source>
        <translation>十六进制</translation>
    </message>
    <message>
        <source>Text</source>
        <translation>文本</translation>
    </message>
    <message>
        <source>WHEELTEC frame: type the 9 bytes of a command frame, the BCC and the 7D tail are added (or type all 11 and they are checked).
Raw hex: any bytes, sent as typed.
Text: characters with a line ending.</source>
        <translation>WHEELTEC 帧：输入控制帧的 9 个字节，自动添加 BCC 和帧尾 7D（或输入全部 11 个字节，由程序校验）。
十六进制：任意字节，按输入原样发送。
文本：字符加所选的换行符。</translation>
    </message>
    <message>
        <source>No line ending</source>
        <translation>不加换行</translation>
    </message>
    <message>
        <source>Send</source>
        <translation>发送</translation>
    </message>
    <message>
        <source>Send every</source>
        <translation>定时发送</translation>
    </message>
    <message>
        <source> ms</source>
        <translation> ms</translation>
    </message>
    <message>
        <source>The last {limit} distinct payloads sent; pick one to put it back in the box</source>
        <translation>最近发送过的 {limit} 条不同内容；选择一条可放回输入框</translation>
    </message>
    <message>
        <source>History</source>
        <translation>历史</translation>
    </message>
    <message>
        <source>Quick send</source>
        <translation>快捷发送</translation>
    </message>
    <message>
        <source>Delay between bytes:</source>
        <translation>字节间隔：</translation>
    </message>
    <message>
        <source>none</source>
        <translation>无</translation>
    </message>
    <message>
        <source>Wait this long between bytes (as CuteCom&apos;s char delay), for a receiver that cannot take bytes back to back. 0: the bytes go out together.</source>
        <translation>每两个字节之间等待这么久（同 CuteCom 的字符延时），用于无法连续接收字节的设备。0：字节连续发出。</translation>
    </message>
    <message>
        <source>Send file…</source>
        <translation>发送文件…</translation>
    </message>
    <message>
        <source>Send a file&apos;s bytes exactly as they are, in chunks paced to the line; STOP, Space or Esc ends it</source>
        <translation>按原样发送文件的字节，按串口速率分块发送；“停止”、空格或 Esc 可中止</translation>
    </message>
    <message>
        <source>Cancel</source>
        <translation>取消</translation>
    </message>
    <message>
        <source>Cancelled.</source>
        <translation>已取消。</translation>
    </message>
    <message>
        <source>Stopped: the link closed.</source>
        <translation>已停止：链路已关闭。</translation>
    </message>
    <message>
        <source>Repeat stopped: the link closed.</source>
        <translation>定时发送已停止：连接已关闭。</translation>
    </message>
    <message>
        <source>Sent {bytes}.</source>
        <translation>已发送 {bytes}。</translation>
    </message>
    <message>
        <source>Something is still being sent: cancel it first.</source>
        <translation>仍有数据正在发送：请先取消。</translation>
    </message>
    <message>
        <source>{name} is {size} MB: files up to {limit} MB can be sent.</source>
        <translation>{name} 大小为 {size} MB：只能发送不超过 {limit} MB 的文件。</translation>
    </message>
    <message>
        <source>Cannot read {name}: {reason}</source>
        <translation>无法读取 {name}：{reason}</translation>
    </message>
    <message>
        <source>{name} is empty: nothing was sent.</source>
        <translation>{name} 是空文件：未发送任何数据。</translation>
    </message>
    <message>
        <source>Repeat stopped: a file is being sent.</source>
        <translation>循环发送已停止：正在发送文件。</translation>
    </message>
    <message>
        <source>Repeat stopped: the macro was changed.</source>
        <translation>重复发送已停止：宏已被修改。</translation>
    </message>
    <message>
        <source>Repeat of “{name}” stopped.</source>
        <translation>“{name}”的重复发送已停止。</translation>
    </message>
    <message>
        <source>Stop</source>
        <translation>停止</translation>
    </message>
    <message>
        <source>vx 100 mm/s (manual example)</source>
        <translation>vx 100 mm/s（手册示例）</translation>
    </message>
    <message>
        <source>7B 00 00 00 64 00 00 00 00   (9 bytes: BCC and 7D are added)</source>
        <translation>7B 00 00 00 64 00 00 00 00   （9 个字节：自动添加 BCC 和 7D）</translation>
    </message>
    <message>
        <source>any bytes, e.g. 7B 00 00 00 00 00 00 00 00 7B 7D</source>
        <translation>任意字节，例如 7B 00 00 00 00 00 00 00 00 7B 7D</translation>
    </message>
    <message>
        <source>text to send</source>
        <translation>要发送的文本</translation>
    </message>
    <message>
        <source>nothing to send</source>
        <translation>没有要发送的内容</translation>
    </message>
    <message>
        <source>Repeat stopped: the entry is not valid.</source>
        <translation>定时发送已停止：输入内容无效。</translation>
    </message>
    <message>
        <source>The entry is not valid: nothing can be sent.</source>
        <translation>输入内容无效：无法发送。</translation>
    </message>
    <message>
        <source>Type something to send.</source>
        <translation>请输入要发送的内容。</translation>
    </message>
    <message>
        <source>Send these {bytes} (Enter)</source>
        <translation>发送这 {bytes}（回车）</translation>
    </message>
    <message>
        <source>… ({bytes} in all)</source>
        <translation>…（共 {bytes}）</translation>
    </message>
    <message>
        <source>1 byte</source>
        <translation>1 字节</translation>
    </message>
    <message>
        <source>{n} bytes</source>
        <translation>{n} 字节</translation>
    </message>
    <message>
        <source>text in {encoding}</source>
        <translation>{encoding} 编码的文本</translation>
    </message>
    <message>
        <source>Stopped: STOP, Space or Esc.</source>
        <translation>已停止：停止按钮、空格或 Esc。</translation>
    </message>
    <message>
        <source>every {ms} ms from a click until it is clicked again, STOP, Space or Esc</source>
        <translation>点击后每 {ms} ms 发送一次，直到再次点击、按“停止”、空格或 Esc</translation>
    </message>
    <message>
        <source>Save as macro</source>
        <translation>保存为宏</translation>
    </message>
    <message>
        <source>Edit macro</source>
        <translation>编辑宏</translation>
    </message>
    <message>
        <source>Rename macro</source>
        <translation>重命名宏</translation>
    </message>
    <message>
        <source>New name:</source>
        <translation>新名称：</translation>
    </message>
    <message>
        <source>Open a port first: nothing was sent.</source>
        <translation>请先打开串口：未发送任何数据。</translation>
    </message>
    <message>
        <source>Save as macro…</source>
        <translation>保存为宏…</translation>
    </message>
    <message>
        <source>Save the entry as a macro: a quick-send button, sent once or again every N ms (right-click a macro to edit, rename, move or remove it)</source>
        <translation>把输入内容保存为宏：一个快捷发送按钮，发送一次或每 N ms 重复发送（右键点击宏可编辑、重命名、移动或删除）</translation>
    </message>
    <message>
        <source>Ticked, Send sends the entry again and again at this interval; it stops when you untick it, on Stop, when the entry becomes invalid or the link closes</source>
        <translation>勾选后，点击“发送”即按此间隔反复发送输入内容；取消勾选、停止、输入无效或连接关闭时停止</translation>
    </message>
    <message>
        <source>Sent the file {name}: {bytes}.</source>
        <translation>已发送文件 {name}：{bytes}。</translation>
    </message>
    <message>
        <source>{sent} of {total} sent.</source>
        <translation>已发送 {sent}，共 {total}。</translation>
    </message>
    <message>
        <source>Stopped by the space key.</source>
        <translation>已被空格键中止。</translation>
    </message>
    <message>
        <source>Stopped: the port closed.</source>
        <translation>已停止：串口已关闭。</translation>
    </message>
    <message>
        <source>Stopped: the window closed.</source>
        <translation>已停止：窗口已关闭。</translation>
    </message>
    <message>
        <source>Stopped: the program was suspended (Ctrl-Z).</source>
        <translation>已停止：程序已被挂起（Ctrl-Z）。</translation>
    </message>
    <message>
        <source>Send a file</source>
        <translation>发送文件</translation>
    </message>
    <message>
        <source>Send starts it: every {ms} ms until you untick it or stop.</source>
        <translation>点击“发送”开始：每 {ms} ms 发送一次，直到取消勾选或停止。</translation>
    </message>
    <message>
        <source>Repeat stopped.</source>
        <translation>定时发送已停止。</translation>
    </message>
    <message>
        <source>Sent {count} times.</source>
        <translation>已发送 {count} 次。</translation>
    </message>
    <message>
        <source>{count} sent</source>
        <translation>已发送 {count} 条</translation>
    </message>
    <message>
        <source>Edit…</source>
        <translation>编辑…</translation>
    </message>
    <message>
        <source>Rename…</source>
        <translation>重命名…</translation>
    </message>
    <message>
        <source>Move left</source>
        <translation>左移</translation>
    </message>
    <message>
        <source>Move right</source>
        <translation>右移</translation>
    </message>
    <message>
        <source>Remove “{name}”</source>
        <translation>删除“{name}”</translation>
    </message>
</context>
<context>
    <name>SessionMenu</name>
    <message>
        <source>&amp;Sessions</source>
        <translation>会话(&amp;S)</translation>
    </message>
    <message>
        <source>Save session “{name}”</source>
        <translation>保存会话“{name}”</translation>
    </message>
    <message>
        <source>Save session</source>
        <translation>保存会话</translation>
    </message>
    <message>
        <source>Save session as…</source>
        <translation>会话另存为…</translation>
    </message>
    <message>
        <source>Rename session…</source>
        <translation>重命名会话…</translation>
    </message>
    <message>
        <source>Delete session…</source>
        <translation>删除会话…</translation>
    </message>
    <message>
        <source>(no session saved yet)</source>
        <translation>（尚未保存任何会话）</translation>
    </message>
    <message>
        <source>Session “{name}” saved.</source>
        <translation>会话“{name}”已保存。</translation>
    </message>
    <message>
        <source>Session “{name}” loaded; its port settings are used at the next Open.</source>
        <translation>会话“{name}”已载入；其串口设置在下次打开串口时生效。</translation>
    </message>
    <message>
        <source>Session “{name}” loaded.</source>
        <translation>会话“{name}”已载入。</translation>
    </message>
    <message>
        <source>Session “{name}” deleted.</source>
        <translation>会话“{name}”已删除。</translation>
    </message>
    <message>
        <source>Name of the session:</source>
        <translation>会话名称：</translation>
    </message>
    <message>
        <source>Rename session</source>
        <translation>重命名会话</translation>
    </message>
    <message>
        <source>New name:</source>
        <translation>新名称：</translation>
    </message>
    <message>
        <source>Delete session</source>
        <translation>删除会话</translation>
    </message>
    <message>
        <source>Delete the session “{name}”?</source>
        <translation>删除会话“{name}”？</translation>
    </message>
</context>
<context>
    <name>TextLog</name>
    <message>
        <source>{n} line(s) came too fast to be logged</source>
        <translation>{n} 行来得太快，未能写入日志</translation>
    </message>
    <message>
        <source>The text log {path} stopped: {reason}</source>
        <translation>文本日志 {path} 已停止：{reason}</translation>
    </message>
</context>
<context>
    <name>TextLogControls</name>
    <message>
        <source>Log to &amp;text file…</source>
        <translation>记录到文本文件(&amp;T)…</translation>
    </message>
    <message>
        <source>Write every line of the traffic pane to a text file, with its time</source>
        <translation>把收发窗格的每一行连同时间写入文本文件</translation>
    </message>
    <message>
        <source>another port</source>
        <translation>另一个串口</translation>
    </message>
    <message>
        <source>{path} is the text log of {port}: pick another file</source>
        <translation>{path} 是 {port} 的文本日志：请另选一个文件</translation>
    </message>
    <message>
        <source>Cannot write the text log {path}: {reason}</source>
        <translation>无法写入文本日志 {path}：{reason}</translation>
    </message>
    <message>
        <source>log started{port}</source>
        <translation>日志开始{port}</translation>
    </message>
    <message>
        <source>Logging to {path}</source>
        <translation>正在记录到 {path}</translation>
    </message>
    <message>
        <source>log stopped</source>
        <translation>日志停止</translation>
    </message>
    <message>
        <source>Text log closed: {n} line(s) in {path}</source>
        <translation>文本日志已关闭：{path} 中共 {n} 行</translation>
    </message>
    <message>
        <source>port lost: {reason}</source>
        <translation>端口丢失：{reason}</translation>
    </message>
    <message>
        <source>port back: {device}</source>
        <translation>端口恢复：{device}</translation>
    </message>
    <message>
        <source>port open: {device}</source>
        <translation>端口打开：{device}</translation>
    </message>
    <message>
        <source>port closed: {device}</source>
        <translation>端口关闭：{device}</translation>
    </message>
    <message>
        <source>Text log</source>
        <translation>文本日志</translation>
    </message>
</context>
<context>
    <name>TextLogDialog</name>
    <message>
        <source>Log to text file</source>
        <translation>记录到文本文件</translation>
    </message>
    <message>
        <source>Browse…</source>
        <translation>浏览…</translation>
    </message>
    <message>
        <source>Hex only</source>
        <translation>仅十六进制</translation>
    </message>
    <message>
        <source>Hex and the decoded reading, as the pane shows</source>
        <translation>十六进制加解码读数（与窗格所示相同）</translation>
    </message>
    <message>
        <source>Begin a new file past</source>
        <translation>超过此大小另起新文件</translation>
    </message>
    <message>
        <source> MB</source>
        <translation> MB</translation>
    </message>
    <message>
        <source> older files kept</source>
        <translation> 个旧文件保留</translation>
    </message>
    <message>
        <source>File (appended to):</source>
        <translation>文件（追加写入）：</translation>
    </message>
    <message>
        <source>Lines:</source>
        <translation>内容：</translation>
    </message>
    <message>
        <source>Size:</source>
        <translation>大小：</translation>
    </message>
    <message>
        <source>Start logging</source>
        <translation>开始记录</translation>
    </message>
    <message>
        <source>Text files (*.txt *.log);;All files (*)</source>
        <translation>文本文件 (*.txt *.log);;所有文件 (*)</translation>
    </message>
    <message>
        <source>{path} is the text log of {port}: pick another file</source>
        <translation>{path} 是 {port} 的文本日志：请另选一个文件</translation>
    </message>
</context>
<context>
    <name>TransportBar</name>
    <message>
        <source>max</source>
        <translation>最快</translation>
    </message>
    <message>
        <source>Replay speed: the recorded pace times this; max: as fast as it can be read</source>
        <translation>回放速度：录制时的节奏乘以此倍数；最快：能读多快就多快</translation>
    </message>
    <message>
        <source>Where the replay is; drag or click to seek. Orange ticks: markers; red: the port was lost</source>
        <translation>回放的位置；拖动或点击以跳转。橙色刻度：标记；红色：端口断开</translation>
    </message>
    <message>
        <source>Markers</source>
        <translation>标记</translation>
    </message>
    <message>
        <source>Go to a marker</source>
        <translation>跳到某个标记</translation>
    </message>
    <message>
        <source>Close capture</source>
        <translation>关闭捕获文件</translation>
    </message>
    <message>
        <source>Play</source>
        <translation>播放</translation>
    </message>
    <message>
        <source>Pause</source>
        <translation>暂停</translation>
    </message>
</context>
<context>
    <name>VerifyDialog</name>
    <message>
        <source>Verify chassis</source>
        <translation>校验底盘</translation>
    </message>
    <message>
        <source>Setup</source>
        <translation>场景</translation>
    </message>
    <message>
        <source>Bench: no motion</source>
        <translation>台架：不运动</translation>
    </message>
    <message>
        <source>Stand: wheels off the ground</source>
        <translation>支架：车轮架空</translation>
    </message>
    <message>
        <source>Floor: room to move</source>
        <translation>地面：有活动空间</translation>
    </message>
    <message>
        <source>I am switching it on now: watch the boot gate and the self-test as checks</source>
        <translation>我现在开机：把启动门限和自检作为检查项观察</translation>
    </message>
    <message>
        <source>Ask me for the optional checks (tilt it by 20°, the distance it drove on the floor)</source>
        <translation>询问我可选检查（倾斜 20°、地面行驶距离）</translation>
    </message>
    <message>
        <source>Model</source>
        <translation>车型</translation>
    </message>
    <message>
        <source>Firmware file</source>
        <translation>固件文件</translation>
    </message>
    <message>
        <source>SHA-256</source>
        <translation>SHA-256 校验值</translation>
    </message>
    <message>
        <source>Operator</source>
        <translation>操作员</translation>
    </message>
    <message>
        <source>Notes</source>
        <translation>备注</translation>
    </message>
    <message>
        <source>Reports folder</source>
        <translation>报告文件夹</translation>
    </message>
    <message>
        <source>Choose…</source>
        <translation>选择…</translation>
    </message>
    <message>
        <source>Change…</source>
        <translation>更改…</translation>
    </message>
    <message>
        <source>optional: the flashed .hex or .bin</source>
        <translation>可选：刷写的 .hex 或 .bin</translation>
    </message>
    <message>
        <source>who runs the check</source>
        <translation>执行检查的人</translation>
    </message>
    <message>
        <source>free text for the report</source>
        <translation>写入报告的自由文本</translation>
    </message>
    <message>
        <source>Check</source>
        <translation>检查项</translation>
    </message>
    <message>
        <source>Verdict</source>
        <translation>结论</translation>
    </message>
    <message>
        <source>Value</source>
        <translation>数值</translation>
    </message>
    <message>
        <source>Limit</source>
        <translation>限值</translation>
    </message>
    <message>
        <source>Why</source>
        <translation>原因</translation>
    </message>
    <message>
        <source>Start</source>
        <translation>开始</translation>
    </message>
    <message>
        <source>STOP (Space)</source>
        <translation>停止（空格）</translation>
    </message>
    <message>
        <source>Save report</source>
        <translation>保存报告</translation>
    </message>
    <message>
        <source>Close</source>
        <translation>关闭</translation>
    </message>
    <message>
        <source>unknown</source>
        <translation>未知</translation>
    </message>
    <message>
        <source>After power-on the firmware ignores every command for about 10 s (the boot gate; on C50X flag_stop stays 0 through it) and then drives itself briefly as a self-test. A failed self-test sets flag_stop to 1 for good. If you switch it on now, tick the box below; otherwise a flag_stop of 1 at the start fails the self-test check at once, and a chassis that answers no command with flag_stop 0 is reported as the self-test / enable switch case (older firmware).</source>
        <translation>上电后固件约 10 秒内忽略所有指令（启动门限；C50X 在此期间 flag_stop 保持 0），随后自行短暂行驶作为自检。自检失败会让 flag_stop 一直为 1。若您现在开机，请勾选下面的选项；否则一开始 flag_stop 为 1 会让自检检查立即失败，而 flag_stop 为 0 且对指令毫无响应的底盘将报告为自检 / 使能开关问题（旧版固件）。</translation>
    </message>
    <message>
        <source>&lt;b&gt;Bench.&lt;/b&gt; Nothing is driven. Switch the chassis on (or leave it on), keep it still and level: the link, the battery and the IMU are checked at rest.</source>
        <translation>&lt;b&gt;台架。&lt;/b&gt;不驱动任何轴。打开底盘电源（或保持开机），使其静止并放平：在静止状态下检查链路、电池和 IMU。</translation>
    </message>
    <message>
        <source>&lt;b&gt;Stand.&lt;/b&gt; Put the chassis on a stand with &lt;b&gt;every wheel off the ground&lt;/b&gt;, then switch it on. Each axis it has is driven at 0.1 m/s or 0.5 rad/s, forward and back, for a few seconds; then zero.</source>
        <translation>&lt;b&gt;支架。&lt;/b&gt;将底盘放在支架上，&lt;b&gt;所有车轮离地&lt;/b&gt;，然后开机。每个轴以 0.1 m/s 或 0.5 rad/s 正反向各驱动几秒，然后发送零速。</translation>
    </message>
    <message>
        <source>&lt;b&gt;Floor.&lt;/b&gt; Put the chassis on the floor with &lt;b&gt;about 1 m clear all around&lt;/b&gt;, then switch it on. It drives each axis at 0.1 m/s or 0.5 rad/s, forward and back, and turns on the spot; then zero.</source>
        <translation>&lt;b&gt;地面。&lt;/b&gt;将底盘放在地面上，&lt;b&gt;四周约 1 m 无障碍&lt;/b&gt;，然后开机。每个轴以 0.1 m/s 或 0.5 rad/s 正反向驱动，并原地转动，然后发送零速。</translation>
    </message>
    <message>
        <source>STOP, Space or Esc ends the check at once and sends zero.</source>
        <translation>停止按钮、空格或 Esc 立即结束检查并发送零速。</translation>
    </message>
    <message>
        <source>The wheels are off the ground: it may drive</source>
        <translation>车轮已离地：允许驱动</translation>
    </message>
    <message>
        <source>The floor is clear around it: it may drive</source>
        <translation>四周地面无障碍：允许驱动</translation>
    </message>
    <message>
        <source>The flashed firmware file</source>
        <translation>刷写的固件文件</translation>
    </message>
    <message>
        <source>Firmware (*.hex *.bin *.elf *.axf);;All files (*)</source>
        <translation>固件 (*.hex *.bin *.elf *.axf);;所有文件 (*)</translation>
    </message>
    <message>
        <source>cannot read it: {error}</source>
        <translation>无法读取：{error}</translation>
    </message>
    <message>
        <source>Where the reports go</source>
        <translation>报告保存位置</translation>
    </message>
    <message>
        <source>Open a port first.</source>
        <translation>请先打开串口。</translation>
    </message>
    <message>
        <source>running…</source>
        <translation>进行中…</translation>
    </message>
    <message>
        <source>pass</source>
        <translation>通过</translation>
    </message>
    <message>
        <source>warn</source>
        <translation>警告</translation>
    </message>
    <message>
        <source>FAIL</source>
        <translation>不通过</translation>
    </message>
    <message>
        <source>n/a</source>
        <translation>不适用</translation>
    </message>
    <message>
        <source>info</source>
        <translation>信息</translation>
    </message>
    <message>
        <source>starting</source>
        <translation>启动中</translation>
    </message>
    <message>
        <source>Now: {what}</source>
        <translation>当前：{what}</translation>
    </message>
    <message>
        <source>{what} ({done:.1f} of {total:.1f} s)</source>
        <translation>{what}（{done:.1f} / {total:.1f} 秒）</translation>
    </message>
    <message>
        <source>driving {axis} {value:g} {unit}</source>
        <translation>驱动 {axis} {value:g} {unit}</translation>
    </message>
    <message>
        <source>zero sent</source>
        <translation>已发送零速</translation>
    </message>
    <message>
        <source>The check ended: {reason}</source>
        <translation>检查已结束：{reason}</translation>
    </message>
    <message>
        <source>INCOMPLETE</source>
        <translation>未完成</translation>
    </message>
    <message>
        <source>{p} pass, {w} warn, {f} fail, {n} n/a, {i} info</source>
        <translation>{p} 项通过，{w} 项警告，{f} 项不通过，{n} 项不适用，{i} 项信息</translation>
    </message>
    <message>
        <source>Stopped: {reason}. Zero was sent.</source>
        <translation>已停止：{reason}。已发送零速。</translation>
    </message>
    <message>
        <source>PASS</source>
        <translation>通过</translation>
    </message>
    <message>
        <source>Done. Save the report to keep it.</source>
        <translation>完成。请保存报告以留存。</translation>
    </message>
    <message>
        <source>STOP</source>
        <translation>停止</translation>
    </message>
    <message>
        <source>STOP (a space typed)</source>
        <translation>停止（输入了空格）</translation>
    </message>
    <message>
        <source>the port was closed</source>
        <translation>串口已关闭</translation>
    </message>
    <message>
        <source>the port went away</source>
        <translation>串口已断开</translation>
    </message>
    <message>
        <source>the window was closed</source>
        <translation>主窗口已关闭</translation>
    </message>
    <message>
        <source>the dialog was closed</source>
        <translation>对话框已关闭</translation>
    </message>
    <message>
        <source>The report was not saved: {error}</source>
        <translation>报告未保存：{error}</translation>
    </message>
    <message>
        <source>Saved:</source>
        <translation>已保存：</translation>
    </message>
</context>
<context>
    <name>capture</name>
    <message>
        <source>cannot write &apos;{path}&apos;: {error}</source>
        <translation>无法写入 &apos;{path}&apos;：{error}</translation>
    </message>
    <message>
        <source>MCAP export needs the mcap package: pip install &apos;wheeltec-assistant[mcap]&apos; (or pip install mcap)</source>
        <translation>导出 MCAP 需要 mcap 包：`pip install &apos;wheeltec-assistant[mcap]&apos;`（或 `pip install mcap`）</translation>
    </message>
    <message>
        <source>cannot read {name}: {error}</source>
        <translation>无法读取 {name}：{error}</translation>
    </message>
    <message>
        <source>{name} is empty: not a capture (nothing was recorded)</source>
        <translation>{name} 是空文件，不是捕获文件（什么也没有录制）</translation>
    </message>
    <message>
        <source>{name} is not a wheeltec capture (it does not start with the capture header); raw bytes can be decoded with decode --file</source>
        <translation>{name} 不是 WHEELTEC 捕获文件（开头没有捕获文件头）；原始字节可以用 decode --file 解码</translation>
    </message>
    <message>
        <source>{name} is not a complete capture: its header line never ends</source>
        <translation>{name} 不是完整的捕获文件：文件头这一行没有结尾</translation>
    </message>
    <message>
        <source>{name} is damaged: its header is not valid JSON</source>
        <translation>{name} 已损坏：文件头不是有效的 JSON</translation>
    </message>
    <message>
        <source>{name} is damaged: {error}</source>
        <translation>{name} 已损坏：{error}</translation>
    </message>
    <message>
        <source>{name} is not a wheeltec capture</source>
        <translation>{name} 不是 WHEELTEC 捕获文件</translation>
    </message>
    <message>
        <source>{name} has no readable format version ({version})</source>
        <translation>{name} 没有可读的格式版本（{version}）</translation>
    </message>
    <message>
        <source>{name} is a capture of format {version}, newer than this program reads ({major}.x): update wheeltec-assistant</source>
        <translation>{name} 是 {version} 格式的捕获文件，比本程序能读取的格式（{major}.x）更新：请升级 `wheeltec-assistant`</translation>
    </message>
    <message>
        <source>{name} has an unknown format version ({version})</source>
        <translation>{name} 的格式版本未知（{version}）</translation>
    </message>
</context>
<context>
    <name>compose</name>
    <message>
        <source>a command frame starts with {header:02X}; you typed {byte:02X} at column {column}</source>
        <translation>控制帧以 {header:02X} 开头；第 {column} 列输入的是 {byte:02X}</translation>
    </message>
    <message>
        <source>BCC 0x{bcc:02X} and tail {tail:02X} appended</source>
        <translation>已添加 BCC 0x{bcc:02X} 和帧尾 {tail:02X}</translation>
    </message>
    <message>
        <source>the tail must be {tail:02X}; you typed {byte:02X} at column {column}</source>
        <translation>帧尾必须是 {tail:02X}；第 {column} 列输入的是 {byte:02X}</translation>
    </message>
    <message>
        <source>BCC 0x{typed:02X} at column {column} should be 0x{bcc:02X} (XOR of bytes 0–8); type just 9 bytes to have it added</source>
        <translation>第 {column} 列的 BCC 0x{typed:02X} 应为 0x{bcc:02X}（第 0–8 字节的异或值）；只输入 9 个字节即可自动添加</translation>
    </message>
    <message>
        <source>BCC 0x{bcc:02X} and tail {tail:02X} checked</source>
        <translation>BCC 0x{bcc:02X} 和帧尾 {tail:02X} 校验通过</translation>
    </message>
    <message>
        <source>a command frame is {body} bytes before its BCC (or {whole} with BCC and tail); you typed {count}</source>
        <translation>控制帧在 BCC 之前有 {body} 个字节（含 BCC 和帧尾共 {whole} 个）；您输入了 {count} 个</translation>
    </message>
    <message>
        <source>sent exactly as typed</source>
        <translation>按输入原样发送</translation>
    </message>
    <message>
        <source>sent exactly as typed; as a command frame its BCC should be 0x{bcc:02X}, so the chassis will drop it</source>
        <translation>按输入原样发送；作为控制帧，其 BCC 应为 0x{bcc:02X}，底盘会丢弃该帧</translation>
    </message>
    <message>
        <source>{char} (U+{code:04X}) at column {column} cannot be written in {encoding}</source>
        <translation>第 {column} 列的 {char}（U+{code:04X}）无法用 {encoding} 编码</translation>
    </message>
    <message>
        <source>{ending} appended</source>
        <translation>已添加 {ending}</translation>
    </message>
</context>
<context>
    <name>hex</name>
    <message>
        <source>line {line}, column {column}</source>
        <translation>第 {line} 行第 {column} 列</translation>
    </message>
    <message>
        <source>column {column}</source>
        <translation>第 {column} 列</translation>
    </message>
    <message>
        <source>&apos;0x&apos; at {where} has no digits after it</source>
        <translation>{where}的 &apos;0x&apos; 后面没有数字</translation>
    </message>
    <message>
        <source>{char} at {where} is not a hex digit</source>
        <translation>{where}的 {char} 不是十六进制数字</translation>
    </message>
    <message>
        <source>&apos;{token}&apos; at {where} has an odd number of hex digits ({count}); write each byte as two digits</source>
        <translation>{where}的 &apos;{token}&apos; 含奇数个十六进制数字（{count} 个）；每个字节请写成两位</translation>
    </message>
</context>
<context>
    <name>link</name>
    <message>
        <source>{line} on</source>
        <translation>{line} 开</translation>
    </message>
    <message>
        <source>{line} off</source>
        <translation>{line} 关</translation>
    </message>
    <message>
        <source>the port went away ({error})</source>
        <translation>串口已断开（{error}）</translation>
    </message>
    <message>
        <source>waiting for the same device to come back</source>
        <translation>等待同一设备重新连接</translation>
    </message>
    <message>
        <source>waiting for the same device ({device}) to come back</source>
        <translation>等待同一设备（{device}）重新连接</translation>
    </message>
    <message>
        <source>reconnected after {seconds:.1f} s</source>
        <translation>断开 {seconds:.1f} s 后已重连</translation>
    </message>
    <message>
        <source>a device came back at {device} but did not answer like a chassis (no uplink frame in {seconds:.1f} s): nothing was sent to it; still waiting for the chassis</source>
        <translation>{device} 上重新出现了一个设备，但它不像底盘那样应答（{seconds:.1f} s 内没有上行帧）：没有向它发送任何数据；仍在等待底盘</translation>
    </message>
    <message>
        <source>closed</source>
        <translation>已关闭</translation>
    </message>
    <message>
        <source>{url} does not exist: is the cable plugged in and the board powered? (pick the port again from the list)</source>
        <translation>{url} 不存在：数据线是否插好、控制板是否已上电？（请从列表中重新选择串口）</translation>
    </message>
    <message>
        <source>{url} is busy: another program (a ROS driver, another serial tool) has it open; close that program first</source>
        <translation>{url} 被占用：另一个程序（ROS 驱动或其他串口工具）已打开它；请先关闭该程序</translation>
    </message>
    <message>
        <source>{url} is in use by another program (Windows: access denied); close that program first</source>
        <translation>{url} 正被另一个程序使用（Windows：拒绝访问）；请先关闭该程序</translation>
    </message>
    <message>
        <source>permission denied on {url}: your user is not in the &apos;dialout&apos; group. Fix: sudo usermod -aG dialout {user} , then log out and back in</source>
        <translation>没有 {url} 的访问权限：当前用户不在 &apos;dialout&apos; 组中。解决方法：sudo usermod -aG dialout {user} ，然后注销并重新登录</translation>
    </message>
    <message>
        <source>{url} refused the line settings: {error}</source>
        <translation>{url} 不接受当前串口参数：{error}</translation>
    </message>
    <message>
        <source>could not open {url}: {error}</source>
        <translation>无法打开 {url}：{error}</translation>
    </message>
    <message>
        <source>{url} is claimed by {holders} in the lock file {lock}: close {holders} or pick another port; if {holders} is not using the port, delete {lock}</source>
        <translation>{url} 已被 {holders} 在锁文件 {lock} 中占用：请关闭 {holders}，或选择其他串口；如果 {holders} 并未使用该串口，请删除 {lock}</translation>
    </message>
    <message>
        <source>{url} is in use by {holders} (lock file {lock}): close {holders} or pick another port</source>
        <translation>{url} 正被 {holders} 占用（锁文件 {lock}）：请关闭 {holders}，或选择其他串口</translation>
    </message>
    <message>
        <source>{url} is in use by {holders}: close {holders} or pick another port</source>
        <translation>{url} 正被 {holders} 占用：请关闭 {holders}，或选择其他串口</translation>
    </message>
    <message>
        <source>{url} is already open in this program ({holder}): close it there or pick another port</source>
        <translation>{url} 已在本程序（{holder}）中打开：请先在那里关闭它，或选择其他串口</translation>
    </message>
    <message>
        <source>this port has no modem lines ({line} not set)</source>
        <translation>此串口没有控制线（未设置 {line}）</translation>
    </message>
    <message>
        <source>could not set {line}: {error}</source>
        <translation>无法设置 {line}：{error}</translation>
    </message>
    <message>
        <source> To open it without a reset: --no-reset, or &apos;Open without a reset&apos; in the line settings.</source>
        <translation> 若要打开时不复位：命令行加 --no-reset，或在串口设置中选择“打开时不复位”。</translation>
    </message>
    <message>
        <source>The chassis sent nothing for {gap:.1f} s after the port opened, then started afresh: it probably restarted as the port opened (or was just switched on). For about 10 s after a start it ignores every command (its boot gate), then drives itself forward for about 2 s (its self-test).{hint}</source>
        <translation>串口打开后底盘 {gap:.1f} 秒没有发送任何数据，然后重新开始发送：它很可能在串口打开时重启了（或刚刚开机）。底盘启动后约 10 秒内会忽略所有命令（开机门限），然后自行向前行驶约 2 秒（自检）。{hint}</translation>
    </message>
    <message>
        <source>The chassis drove itself forward {seconds:.0f} s after the port opened: its self-test after a start. It did restart as the port opened; commands take effect from now on.</source>
        <translation>串口打开 {seconds:.0f} 秒后底盘自行向前行驶：这是启动后的自检。它确实在串口打开时重启了；从现在起命令生效。</translation>
    </message>
    <message>
        <source>The chassis drove itself forward {seconds:.0f} s after the port opened: its self-test after a start, so it was switched on or restarted about then (perhaps by the port opening). Commands take effect from now on.</source>
        <translation>串口打开 {seconds:.0f} 秒后底盘自行向前行驶：这是启动后的自检，说明它大约在那时开机或重启（可能是串口打开导致的）。从现在起命令生效。</translation>
    </message>
</context>
</TS>
