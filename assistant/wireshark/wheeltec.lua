-- wheeltec.lua: a Wireshark dissector for the serial frames of WHEELTEC robot chassis.
--
-- It reads the pcap files `wheeltec-assistant export --to pcap` writes (link type 250,
-- LINKTYPE_RTAC_SERIAL): a packet per read (RX, what the chassis sent) and per write (TX,
-- what it was sent), and a packet per event of the capture (RTAC STATUS_CHANGE, or DATA_LOST
-- for a link lost, whose payload is the event's JSON object: a marker, the port opened or
-- closed, the link lost and back, DTR or RTS changed).
--
-- Install it with `wheeltec-assistant wireshark-plugin --install` (into the personal Lua
-- plugins folder: ~/.local/lib/wireshark/plugins/ on Linux and macOS,
-- %APPDATA%\Wireshark\plugins\ on Windows), or load it for one run:
--     tshark -X lua_script:wheeltec.lua -r run.pcap -Y "wheeltec.bcc_ok == 0"
--
-- What it shows, per packet: every frame that packet completed, with every field in SI
-- units (wheeltec.vx, wheeltec.battery, ... for what the chassis sends; wheeltec.command.vx,
-- ... for what it is sent, read by the command's mode), its stream offset (wheeltec.offset,
-- the offset decode --json and the exports give), its BCC as good or bad (wheeltec.bcc_ok,
-- an expert info when bad); bytes of no frame (wheeltec.stray); the capture's events
-- (wheeltec.event, wheeltec.event.text, ...).  A frame split across packets is shown,
-- reassembled, in the packet that brought its last byte; the earlier packets point to it
-- (once Wireshark has read the whole file: tshark needs -2 for that).
--
-- The byte stream of each direction is parsed as assistant/protocol/parser.py parses it
-- (protocol.md, "How readers should parse"): a frame is taken only when its header, length,
-- tail and BCC all match; after a failed candidate the scan moves on by ONE byte; a candidate
-- whose header and tail fit but whose BCC does not is a bad frame when all of its bytes are
-- stray.  The parser is flushed where the assistant's is: when a direction was quiet for
-- 0.25 s with bytes held, and when the link was lost or the port closed.  Bytes still
-- waiting for the rest of a frame at the very end of the file are not shown.

-- BEGIN GENERATED FIELD TABLES: written by `python -m assistant.wireshark.generate` from
-- assistant/protocol/fields.py; do not edit them here (a test compares them).
local GEN = {}

-- A line quiet this long with bytes held is flushed (link.core.IDLE_FLUSH_S).
GEN.IDLE_FLUSH_US = 250000

-- Every ProtoField: display-filter name, label, type, description.
GEN.FIELDS = {
  {abbr = "wheeltec.header", label = "header", kind = "u8hex", blurb = "Frame start byte, by frame type: 0x7B uplink, command; 0x7C recharge; 0xFA ultrasonic."},
  {abbr = "wheeltec.flag_stop", label = "flag_stop", kind = "u8", blurb = "0 = motors enabled; non-zero = stopped (battery < 20 V, e-stop switch off, failed self-check or a drive fault, by firmware). A state, not an ack."},
  {abbr = "wheeltec.vx", label = "X velocity (m/s)", kind = "double", blurb = "Measured forward speed (wheel encoders, forward kinematics); + = forward."},
  {abbr = "wheeltec.vy", label = "Y velocity (m/s)", kind = "double", blurb = "Measured sideways speed; + = left. Non-zero only on mecanum and omni chassis."},
  {abbr = "wheeltec.vz", label = "Z velocity (rad/s)", kind = "double", blurb = "Measured yaw rate; + = counter-clockwise seen from above (REP-103, as the firmware does; the manual's §1.1 says clockwise)."},
  {abbr = "wheeltec.ax", label = "accel X (m/s²)", kind = "double", blurb = "Accelerometer, + = forward; raw ÷ 1672 = m/s² (±2 g)."},
  {abbr = "wheeltec.ay", label = "accel Y (m/s²)", kind = "double", blurb = "Accelerometer, + = left; raw ÷ 1672 = m/s² (±2 g)."},
  {abbr = "wheeltec.az", label = "accel Z (m/s²)", kind = "double", blurb = "Accelerometer, + = up; raw ÷ 1672 = m/s² (±2 g). Keeps gravity: about +9.8 (raw ≈ 16384) at rest."},
  {abbr = "wheeltec.gx", label = "gyro X (rad/s)", kind = "double", blurb = "Gyroscope, right-hand rule about the axis; raw ÷ 3753 = rad/s (±500 °/s)."},
  {abbr = "wheeltec.gy", label = "gyro Y (rad/s)", kind = "double", blurb = "Gyroscope, right-hand rule about the axis; raw ÷ 3753 = rad/s (±500 °/s)."},
  {abbr = "wheeltec.gz", label = "gyro Z (rad/s)", kind = "double", blurb = "Gyroscope, + = counter-clockwise seen from above (REP-103); raw ÷ 3753 = rad/s (±500 °/s). Sent as 0 while flag_stop is set."},
  {abbr = "wheeltec.battery", label = "battery (V)", kind = "double", blurb = "Battery voltage in mV, unsigned (the firmware declares it signed). 6S: 20.0 V empty, 25.2 V full; motors stop below 20 V."},
  {abbr = "wheeltec.bcc", label = "BCC", kind = "u8hex", blurb = "Checksum: XOR of every byte of the frame before it, the header included."},
  {abbr = "wheeltec.tail", label = "tail", kind = "u8hex", blurb = "Frame end byte, by frame type: 0x7D uplink, command; 0x7F recharge; 0xFC ultrasonic."},
  {abbr = "wheeltec.charge_current", label = "charging current (A)", kind = "double", blurb = "Current into the battery from the dock."},
  {abbr = "wheeltec.ir_receivers", label = "IR receivers", kind = "u8", blurb = "How many infrared receivers see the dock (0–4)."},
  {abbr = "wheeltec.charging", label = "charging", kind = "u8", blurb = "1 while the battery is charging."},
  {abbr = "wheeltec.recharge_mode", label = "recharge mode", kind = "u8", blurb = "1 while the chassis is in auto-recharge mode."},
  {abbr = "wheeltec.distance1", label = "ultrasonic 1 (m)", kind = "double", blurb = "Distance measured by ultrasonic sensor 1."},
  {abbr = "wheeltec.distance2", label = "ultrasonic 2 (m)", kind = "double", blurb = "Distance measured by ultrasonic sensor 2."},
  {abbr = "wheeltec.distance3", label = "ultrasonic 3 (m)", kind = "double", blurb = "Distance measured by ultrasonic sensor 3."},
  {abbr = "wheeltec.distance4", label = "ultrasonic 4 (m)", kind = "double", blurb = "Distance measured by ultrasonic sensor 4."},
  {abbr = "wheeltec.distance5", label = "ultrasonic 5 (m)", kind = "double", blurb = "Distance measured by ultrasonic sensor 5."},
  {abbr = "wheeltec.distance6", label = "ultrasonic 6 (m)", kind = "double", blurb = "Distance measured by ultrasonic sensor 6."},
  {abbr = "wheeltec.faults", label = "fault bits", kind = "u32", blurb = "Self-check fault bits; 0 = no fault."},
  {abbr = "wheeltec.command.mode", label = "mode", kind = "u8", blurb = "\"Reserved\" in the manual. 0 = velocity control; 1/2 = auto-recharge; 3 = IR-docking speeds; 4 = RGB light (bytes 3–5 are R, G, B)."},
  {abbr = "wheeltec.command.flag", label = "flag", kind = "u8", blurb = "\"Reserved\" in the manual. Ignored by C50X/C50C; on the S-series a non-zero value turns its command watchdog off."},
  {abbr = "wheeltec.command.vx", label = "X velocity (m/s)", kind = "double", blurb = "Target forward speed; + = forward. Firmware clamps to 3.5 m/s and ramps at about 2 m/s²."},
  {abbr = "wheeltec.command.vy", label = "Y velocity (m/s)", kind = "double", blurb = "Target sideways speed; + = left. Mecanum and omni only."},
  {abbr = "wheeltec.command.vz", label = "Z velocity (rad/s)", kind = "double", blurb = "Target yaw rate; + = counter-clockwise seen from above (REP-103). Ackermann turns it into a steering angle."},
  {abbr = "wheeltec.command.dock_vx", label = "docking X speed (m/s)", kind = "double", blurb = "Forward speed the robot docks at; + = forward."},
  {abbr = "wheeltec.command.dock_vy", label = "docking Y speed (m/s)", kind = "double", blurb = "Sideways speed the robot docks at; + = left (mecanum and omni only)."},
  {abbr = "wheeltec.command.dock_vz", label = "docking Z speed (rad/s)", kind = "double", blurb = "Yaw rate the robot docks at; + = counter-clockwise seen from above (REP-103)."},
  {abbr = "wheeltec.command.r", label = "red", kind = "u8", blurb = "Red brightness, 0–255; used when byte 2 is 1."},
  {abbr = "wheeltec.command.g", label = "green", kind = "u8", blurb = "Green brightness, 0–255; used when byte 2 is 1."},
  {abbr = "wheeltec.command.b", label = "blue", kind = "u8", blurb = "Blue brightness, 0–255; used when byte 2 is 1."},
  {abbr = "wheeltec.command.byte6", label = "byte 6 (unused)", kind = "u8", blurb = "Not read by the firmware in mode 4; normally 0."},
  {abbr = "wheeltec.command.byte7", label = "byte 7 (unused)", kind = "u8", blurb = "Not read by the firmware in mode 4; normally 0."},
  {abbr = "wheeltec.command.byte8", label = "byte 8 (unused)", kind = "u8", blurb = "Not read by the firmware in mode 4; normally 0."},
  {abbr = "wheeltec.command.buzzer", label = "buzzer", kind = "u8", blurb = "0xF0 toggles the buzzer: on if it was off, off if it was on."},
  {abbr = "wheeltec.command.byte3", label = "byte 3 (unused)", kind = "u8", blurb = "Not read by the firmware in mode 0x0F; normally 0."},
  {abbr = "wheeltec.command.byte4", label = "byte 4 (unused)", kind = "u8", blurb = "Not read by the firmware in mode 0x0F; normally 0."},
  {abbr = "wheeltec.command.byte5", label = "byte 5 (unused)", kind = "u8", blurb = "Not read by the firmware in mode 0x0F; normally 0."},
  {abbr = "wheeltec.command.byte2", label = "byte 2", kind = "u8", blurb = "What this byte means in this mode is not known; shown raw."},
}

-- The field tables, one per frame type and per command mode.
GEN.TABLES = {
  uplink = {
    name = "uplink", direction = "up", length = 24, header = 0x7B, tail = 0x7D,
    label = {en = "uplink status frame", zh = "上行状态帧"},
    fields = {
      {name = "header", abbr = "wheeltec.header", offset = 0, size = 1, kind = "const", label = {en = "header", zh = "帧头"}, value = 0x7B},
      {name = "flag_stop", abbr = "wheeltec.flag_stop", offset = 1, size = 1, kind = "u8", label = {en = "flag_stop", zh = "停止标志 flag_stop"}, meanings = {[0] = {en = "motors enabled", zh = "电机使能"}}, other = {en = "stopped: motors disabled", zh = "停止：电机失能"}},
      {name = "vx", abbr = "wheeltec.vx", offset = 2, size = 2, kind = "i16", label = {en = "X velocity", zh = "X 轴速度"}, divisor = 1000, decimals = 3, unit = "m/s", raw_unit = "mm/s"},
      {name = "vy", abbr = "wheeltec.vy", offset = 4, size = 2, kind = "i16", label = {en = "Y velocity", zh = "Y 轴速度"}, divisor = 1000, decimals = 3, unit = "m/s", raw_unit = "mm/s"},
      {name = "vz", abbr = "wheeltec.vz", offset = 6, size = 2, kind = "i16", label = {en = "Z velocity", zh = "Z 轴速度"}, divisor = 1000, decimals = 3, unit = "rad/s", raw_unit = "mrad/s"},
      {name = "ax", abbr = "wheeltec.ax", offset = 8, size = 2, kind = "i16", label = {en = "accel X", zh = "X 轴加速度"}, divisor = 1672, decimals = 4, unit = "m/s²", raw_unit = "LSB"},
      {name = "ay", abbr = "wheeltec.ay", offset = 10, size = 2, kind = "i16", label = {en = "accel Y", zh = "Y 轴加速度"}, divisor = 1672, decimals = 4, unit = "m/s²", raw_unit = "LSB"},
      {name = "az", abbr = "wheeltec.az", offset = 12, size = 2, kind = "i16", label = {en = "accel Z", zh = "Z 轴加速度"}, divisor = 1672, decimals = 4, unit = "m/s²", raw_unit = "LSB"},
      {name = "gx", abbr = "wheeltec.gx", offset = 14, size = 2, kind = "i16", label = {en = "gyro X", zh = "X 轴角速度"}, divisor = 3753, decimals = 4, unit = "rad/s", raw_unit = "LSB"},
      {name = "gy", abbr = "wheeltec.gy", offset = 16, size = 2, kind = "i16", label = {en = "gyro Y", zh = "Y 轴角速度"}, divisor = 3753, decimals = 4, unit = "rad/s", raw_unit = "LSB"},
      {name = "gz", abbr = "wheeltec.gz", offset = 18, size = 2, kind = "i16", label = {en = "gyro Z", zh = "Z 轴角速度"}, divisor = 3753, decimals = 4, unit = "rad/s", raw_unit = "LSB"},
      {name = "battery", abbr = "wheeltec.battery", offset = 20, size = 2, kind = "u16", label = {en = "battery", zh = "电池电压"}, divisor = 1000, decimals = 3, unit = "V", raw_unit = "mV"},
      {name = "bcc", abbr = "wheeltec.bcc", offset = 22, size = 1, kind = "bcc", label = {en = "BCC", zh = "BCC 校验"}},
      {name = "tail", abbr = "wheeltec.tail", offset = 23, size = 1, kind = "const", label = {en = "tail", zh = "帧尾"}, value = 0x7D},
    },
  },
  recharge = {
    name = "recharge", direction = "up", length = 8, header = 0x7C, tail = 0x7F,
    label = {en = "auto-recharge frame", zh = "自动回充帧"},
    fields = {
      {name = "header", abbr = "wheeltec.header", offset = 0, size = 1, kind = "const", label = {en = "header", zh = "帧头"}, value = 0x7C},
      {name = "charge_current", abbr = "wheeltec.charge_current", offset = 1, size = 2, kind = "i16", label = {en = "charging current", zh = "充电电流"}, divisor = 1000, decimals = 3, unit = "A", raw_unit = "mA"},
      {name = "ir_receivers", abbr = "wheeltec.ir_receivers", offset = 3, size = 1, kind = "u8", label = {en = "IR receivers", zh = "红外接收数"}},
      {name = "charging", abbr = "wheeltec.charging", offset = 4, size = 1, kind = "u8", label = {en = "charging", zh = "正在充电"}, meanings = {[0] = {en = "not charging", zh = "未充电"}, [1] = {en = "charging", zh = "充电中"}}},
      {name = "recharge_mode", abbr = "wheeltec.recharge_mode", offset = 5, size = 1, kind = "u8", label = {en = "recharge mode", zh = "回充模式"}, meanings = {[0] = {en = "off", zh = "关闭"}, [1] = {en = "on", zh = "开启"}}},
      {name = "bcc", abbr = "wheeltec.bcc", offset = 6, size = 1, kind = "bcc", label = {en = "BCC", zh = "BCC 校验"}},
      {name = "tail", abbr = "wheeltec.tail", offset = 7, size = 1, kind = "const", label = {en = "tail", zh = "帧尾"}, value = 0x7F},
    },
  },
  ultrasonic = {
    name = "ultrasonic", direction = "up", length = 19, header = 0xFA, tail = 0xFC,
    label = {en = "S-series ultrasonic frame", zh = "S 系列超声波帧"},
    fields = {
      {name = "header", abbr = "wheeltec.header", offset = 0, size = 1, kind = "const", label = {en = "header", zh = "帧头"}, value = 0xFA},
      {name = "distance1", abbr = "wheeltec.distance1", offset = 1, size = 2, kind = "i16", label = {en = "ultrasonic 1", zh = "超声波 1"}, divisor = 1000, decimals = 3, unit = "m", raw_unit = "mm"},
      {name = "distance2", abbr = "wheeltec.distance2", offset = 3, size = 2, kind = "i16", label = {en = "ultrasonic 2", zh = "超声波 2"}, divisor = 1000, decimals = 3, unit = "m", raw_unit = "mm"},
      {name = "distance3", abbr = "wheeltec.distance3", offset = 5, size = 2, kind = "i16", label = {en = "ultrasonic 3", zh = "超声波 3"}, divisor = 1000, decimals = 3, unit = "m", raw_unit = "mm"},
      {name = "distance4", abbr = "wheeltec.distance4", offset = 7, size = 2, kind = "i16", label = {en = "ultrasonic 4", zh = "超声波 4"}, divisor = 1000, decimals = 3, unit = "m", raw_unit = "mm"},
      {name = "distance5", abbr = "wheeltec.distance5", offset = 9, size = 2, kind = "i16", label = {en = "ultrasonic 5", zh = "超声波 5"}, divisor = 1000, decimals = 3, unit = "m", raw_unit = "mm"},
      {name = "distance6", abbr = "wheeltec.distance6", offset = 11, size = 2, kind = "i16", label = {en = "ultrasonic 6", zh = "超声波 6"}, divisor = 1000, decimals = 3, unit = "m", raw_unit = "mm"},
      {name = "faults", abbr = "wheeltec.faults", offset = 13, size = 4, kind = "u32", label = {en = "fault bits", zh = "故障位"}, meanings = {[0] = {en = "no fault", zh = "无故障"}}, other = {en = "fault reported", zh = "有故障"}},
      {name = "bcc", abbr = "wheeltec.bcc", offset = 17, size = 1, kind = "bcc", label = {en = "BCC", zh = "BCC 校验"}},
      {name = "tail", abbr = "wheeltec.tail", offset = 18, size = 1, kind = "const", label = {en = "tail", zh = "帧尾"}, value = 0xFC},
    },
  },
  command = {
    name = "command", direction = "down", length = 11, header = 0x7B, tail = 0x7D,
    label = {en = "velocity command frame", zh = "速度控制帧"},
    fields = {
      {name = "header", abbr = "wheeltec.header", offset = 0, size = 1, kind = "const", label = {en = "header", zh = "帧头"}, value = 0x7B},
      {name = "mode", abbr = "wheeltec.command.mode", offset = 1, size = 1, kind = "u8", label = {en = "mode", zh = "模式"}, meanings = {[0] = {en = "velocity control", zh = "速度控制"}, [1] = {en = "auto-recharge", zh = "自动回充"}, [2] = {en = "auto-recharge", zh = "自动回充"}, [3] = {en = "set IR-docking speeds", zh = "设置红外对接速度"}, [4] = {en = "RGB light: bytes 3–5 are R, G, B", zh = "RGB 灯：第 3–5 字节为 R、G、B"}, [15] = {en = "buzzer, a debug feature", zh = "蜂鸣器，调试功能"}}, other = {en = "unknown mode", zh = "未知模式"}},
      {name = "flag", abbr = "wheeltec.command.flag", offset = 2, size = 1, kind = "u8", label = {en = "flag", zh = "标志"}},
      {name = "vx", abbr = "wheeltec.command.vx", offset = 3, size = 2, kind = "i16", label = {en = "X velocity", zh = "X 轴速度"}, divisor = 1000, decimals = 3, unit = "m/s", raw_unit = "mm/s"},
      {name = "vy", abbr = "wheeltec.command.vy", offset = 5, size = 2, kind = "i16", label = {en = "Y velocity", zh = "Y 轴速度"}, divisor = 1000, decimals = 3, unit = "m/s", raw_unit = "mm/s"},
      {name = "vz", abbr = "wheeltec.command.vz", offset = 7, size = 2, kind = "i16", label = {en = "Z velocity", zh = "Z 轴速度"}, divisor = 1000, decimals = 3, unit = "rad/s", raw_unit = "mrad/s"},
      {name = "bcc", abbr = "wheeltec.bcc", offset = 9, size = 1, kind = "bcc", label = {en = "BCC", zh = "BCC 校验"}},
      {name = "tail", abbr = "wheeltec.tail", offset = 10, size = 1, kind = "const", label = {en = "tail", zh = "帧尾"}, value = 0x7D},
    },
  },
  command_recharge = {
    name = "command_recharge", direction = "down", length = 11, header = 0x7B, tail = 0x7D,
    label = {en = "auto-recharge command frame", zh = "自动回充控制帧"},
    fields = {
      {name = "header", abbr = "wheeltec.header", offset = 0, size = 1, kind = "const", label = {en = "header", zh = "帧头"}, value = 0x7B},
      {name = "mode", abbr = "wheeltec.command.mode", offset = 1, size = 1, kind = "u8", label = {en = "mode", zh = "模式"}, meanings = {[0] = {en = "velocity control", zh = "速度控制"}, [1] = {en = "auto-recharge", zh = "自动回充"}, [2] = {en = "auto-recharge", zh = "自动回充"}, [3] = {en = "set IR-docking speeds", zh = "设置红外对接速度"}, [4] = {en = "RGB light: bytes 3–5 are R, G, B", zh = "RGB 灯：第 3–5 字节为 R、G、B"}, [15] = {en = "buzzer, a debug feature", zh = "蜂鸣器，调试功能"}}, other = {en = "unknown mode", zh = "未知模式"}},
      {name = "flag", abbr = "wheeltec.command.flag", offset = 2, size = 1, kind = "u8", label = {en = "flag", zh = "标志"}},
      {name = "vx", abbr = "wheeltec.command.vx", offset = 3, size = 2, kind = "i16", label = {en = "X velocity", zh = "X 轴速度"}, divisor = 1000, decimals = 3, unit = "m/s", raw_unit = "mm/s"},
      {name = "vy", abbr = "wheeltec.command.vy", offset = 5, size = 2, kind = "i16", label = {en = "Y velocity", zh = "Y 轴速度"}, divisor = 1000, decimals = 3, unit = "m/s", raw_unit = "mm/s"},
      {name = "vz", abbr = "wheeltec.command.vz", offset = 7, size = 2, kind = "i16", label = {en = "Z velocity", zh = "Z 轴速度"}, divisor = 1000, decimals = 3, unit = "rad/s", raw_unit = "mrad/s"},
      {name = "bcc", abbr = "wheeltec.bcc", offset = 9, size = 1, kind = "bcc", label = {en = "BCC", zh = "BCC 校验"}},
      {name = "tail", abbr = "wheeltec.tail", offset = 10, size = 1, kind = "const", label = {en = "tail", zh = "帧尾"}, value = 0x7D},
    },
  },
  command_docking = {
    name = "command_docking", direction = "down", length = 11, header = 0x7B, tail = 0x7D,
    label = {en = "docking-speed frame", zh = "对接速度设置帧"},
    fields = {
      {name = "header", abbr = "wheeltec.header", offset = 0, size = 1, kind = "const", label = {en = "header", zh = "帧头"}, value = 0x7B},
      {name = "mode", abbr = "wheeltec.command.mode", offset = 1, size = 1, kind = "u8", label = {en = "mode", zh = "模式"}, meanings = {[0] = {en = "velocity control", zh = "速度控制"}, [1] = {en = "auto-recharge", zh = "自动回充"}, [2] = {en = "auto-recharge", zh = "自动回充"}, [3] = {en = "set IR-docking speeds", zh = "设置红外对接速度"}, [4] = {en = "RGB light: bytes 3–5 are R, G, B", zh = "RGB 灯：第 3–5 字节为 R、G、B"}, [15] = {en = "buzzer, a debug feature", zh = "蜂鸣器，调试功能"}}, other = {en = "unknown mode", zh = "未知模式"}},
      {name = "flag", abbr = "wheeltec.command.flag", offset = 2, size = 1, kind = "u8", label = {en = "flag", zh = "标志"}},
      {name = "dock_vx", abbr = "wheeltec.command.dock_vx", offset = 3, size = 2, kind = "i16", label = {en = "docking X speed", zh = "对接 X 轴速度"}, divisor = 1000, decimals = 3, unit = "m/s", raw_unit = "mm/s"},
      {name = "dock_vy", abbr = "wheeltec.command.dock_vy", offset = 5, size = 2, kind = "i16", label = {en = "docking Y speed", zh = "对接 Y 轴速度"}, divisor = 1000, decimals = 3, unit = "m/s", raw_unit = "mm/s"},
      {name = "dock_vz", abbr = "wheeltec.command.dock_vz", offset = 7, size = 2, kind = "i16", label = {en = "docking Z speed", zh = "对接 Z 轴速度"}, divisor = 1000, decimals = 3, unit = "rad/s", raw_unit = "mrad/s"},
      {name = "bcc", abbr = "wheeltec.bcc", offset = 9, size = 1, kind = "bcc", label = {en = "BCC", zh = "BCC 校验"}},
      {name = "tail", abbr = "wheeltec.tail", offset = 10, size = 1, kind = "const", label = {en = "tail", zh = "帧尾"}, value = 0x7D},
    },
  },
  command_lights = {
    name = "command_lights", direction = "down", length = 11, header = 0x7B, tail = 0x7D,
    label = {en = "S-series lights frame", zh = "S 系列灯光帧"},
    fields = {
      {name = "header", abbr = "wheeltec.header", offset = 0, size = 1, kind = "const", label = {en = "header", zh = "帧头"}, value = 0x7B},
      {name = "mode", abbr = "wheeltec.command.mode", offset = 1, size = 1, kind = "u8", label = {en = "mode", zh = "模式"}, meanings = {[0] = {en = "velocity control", zh = "速度控制"}, [1] = {en = "auto-recharge", zh = "自动回充"}, [2] = {en = "auto-recharge", zh = "自动回充"}, [3] = {en = "set IR-docking speeds", zh = "设置红外对接速度"}, [4] = {en = "RGB light: bytes 3–5 are R, G, B", zh = "RGB 灯：第 3–5 字节为 R、G、B"}, [15] = {en = "buzzer, a debug feature", zh = "蜂鸣器，调试功能"}}, other = {en = "unknown mode", zh = "未知模式"}},
      {name = "flag", abbr = "wheeltec.command.flag", offset = 2, size = 1, kind = "u8", label = {en = "flag: set colour", zh = "标志：设置颜色"}, meanings = {[0] = {en = "back to default", zh = "恢复默认"}, [1] = {en = "set colour", zh = "设置颜色"}}, other = {en = "neither 1 (set) nor 0 (default)", zh = "既非 1（设置）也非 0（默认）"}},
      {name = "r", abbr = "wheeltec.command.r", offset = 3, size = 1, kind = "u8", label = {en = "red", zh = "红"}},
      {name = "g", abbr = "wheeltec.command.g", offset = 4, size = 1, kind = "u8", label = {en = "green", zh = "绿"}},
      {name = "b", abbr = "wheeltec.command.b", offset = 5, size = 1, kind = "u8", label = {en = "blue", zh = "蓝"}},
      {name = "byte6", abbr = "wheeltec.command.byte6", offset = 6, size = 1, kind = "u8", label = {en = "byte 6 (unused)", zh = "第 6 字节（未用）"}},
      {name = "byte7", abbr = "wheeltec.command.byte7", offset = 7, size = 1, kind = "u8", label = {en = "byte 7 (unused)", zh = "第 7 字节（未用）"}},
      {name = "byte8", abbr = "wheeltec.command.byte8", offset = 8, size = 1, kind = "u8", label = {en = "byte 8 (unused)", zh = "第 8 字节（未用）"}},
      {name = "bcc", abbr = "wheeltec.bcc", offset = 9, size = 1, kind = "bcc", label = {en = "BCC", zh = "BCC 校验"}},
      {name = "tail", abbr = "wheeltec.tail", offset = 10, size = 1, kind = "const", label = {en = "tail", zh = "帧尾"}, value = 0x7D},
    },
  },
  command_buzzer = {
    name = "command_buzzer", direction = "down", length = 11, header = 0x7B, tail = 0x7D,
    label = {en = "S-series buzzer frame", zh = "S 系列蜂鸣器帧"},
    fields = {
      {name = "header", abbr = "wheeltec.header", offset = 0, size = 1, kind = "const", label = {en = "header", zh = "帧头"}, value = 0x7B},
      {name = "mode", abbr = "wheeltec.command.mode", offset = 1, size = 1, kind = "u8", label = {en = "mode", zh = "模式"}, meanings = {[0] = {en = "velocity control", zh = "速度控制"}, [1] = {en = "auto-recharge", zh = "自动回充"}, [2] = {en = "auto-recharge", zh = "自动回充"}, [3] = {en = "set IR-docking speeds", zh = "设置红外对接速度"}, [4] = {en = "RGB light: bytes 3–5 are R, G, B", zh = "RGB 灯：第 3–5 字节为 R、G、B"}, [15] = {en = "buzzer, a debug feature", zh = "蜂鸣器，调试功能"}}, other = {en = "unknown mode", zh = "未知模式"}},
      {name = "buzzer", abbr = "wheeltec.command.buzzer", offset = 2, size = 1, kind = "u8", label = {en = "buzzer", zh = "蜂鸣器"}, meanings = {[240] = {en = "toggle the buzzer", zh = "切换蜂鸣器"}}, other = {en = "not 0xF0: the buzzer is not toggled", zh = "不是 0xF0：蜂鸣器不切换"}},
      {name = "byte3", abbr = "wheeltec.command.byte3", offset = 3, size = 1, kind = "u8", label = {en = "byte 3 (unused)", zh = "第 3 字节（未用）"}},
      {name = "byte4", abbr = "wheeltec.command.byte4", offset = 4, size = 1, kind = "u8", label = {en = "byte 4 (unused)", zh = "第 4 字节（未用）"}},
      {name = "byte5", abbr = "wheeltec.command.byte5", offset = 5, size = 1, kind = "u8", label = {en = "byte 5 (unused)", zh = "第 5 字节（未用）"}},
      {name = "byte6", abbr = "wheeltec.command.byte6", offset = 6, size = 1, kind = "u8", label = {en = "byte 6 (unused)", zh = "第 6 字节（未用）"}},
      {name = "byte7", abbr = "wheeltec.command.byte7", offset = 7, size = 1, kind = "u8", label = {en = "byte 7 (unused)", zh = "第 7 字节（未用）"}},
      {name = "byte8", abbr = "wheeltec.command.byte8", offset = 8, size = 1, kind = "u8", label = {en = "byte 8 (unused)", zh = "第 8 字节（未用）"}},
      {name = "bcc", abbr = "wheeltec.bcc", offset = 9, size = 1, kind = "bcc", label = {en = "BCC", zh = "BCC 校验"}},
      {name = "tail", abbr = "wheeltec.tail", offset = 10, size = 1, kind = "const", label = {en = "tail", zh = "帧尾"}, value = 0x7D},
    },
  },
  command_raw = {
    name = "command_raw", direction = "down", length = 11, header = 0x7B, tail = 0x7D,
    label = {en = "command frame of an unknown mode", zh = "未知模式的控制帧"},
    fields = {
      {name = "header", abbr = "wheeltec.header", offset = 0, size = 1, kind = "const", label = {en = "header", zh = "帧头"}, value = 0x7B},
      {name = "mode", abbr = "wheeltec.command.mode", offset = 1, size = 1, kind = "u8", label = {en = "mode", zh = "模式"}, meanings = {[0] = {en = "velocity control", zh = "速度控制"}, [1] = {en = "auto-recharge", zh = "自动回充"}, [2] = {en = "auto-recharge", zh = "自动回充"}, [3] = {en = "set IR-docking speeds", zh = "设置红外对接速度"}, [4] = {en = "RGB light: bytes 3–5 are R, G, B", zh = "RGB 灯：第 3–5 字节为 R、G、B"}, [15] = {en = "buzzer, a debug feature", zh = "蜂鸣器，调试功能"}}, other = {en = "unknown mode", zh = "未知模式"}},
      {name = "byte2", abbr = "wheeltec.command.byte2", offset = 2, size = 1, kind = "u8", label = {en = "byte 2", zh = "第 2 字节"}},
      {name = "byte3", abbr = "wheeltec.command.byte3", offset = 3, size = 1, kind = "u8", label = {en = "byte 3", zh = "第 3 字节"}},
      {name = "byte4", abbr = "wheeltec.command.byte4", offset = 4, size = 1, kind = "u8", label = {en = "byte 4", zh = "第 4 字节"}},
      {name = "byte5", abbr = "wheeltec.command.byte5", offset = 5, size = 1, kind = "u8", label = {en = "byte 5", zh = "第 5 字节"}},
      {name = "byte6", abbr = "wheeltec.command.byte6", offset = 6, size = 1, kind = "u8", label = {en = "byte 6", zh = "第 6 字节"}},
      {name = "byte7", abbr = "wheeltec.command.byte7", offset = 7, size = 1, kind = "u8", label = {en = "byte 7", zh = "第 7 字节"}},
      {name = "byte8", abbr = "wheeltec.command.byte8", offset = 8, size = 1, kind = "u8", label = {en = "byte 8", zh = "第 8 字节"}},
      {name = "bcc", abbr = "wheeltec.bcc", offset = 9, size = 1, kind = "bcc", label = {en = "BCC", zh = "BCC 校验"}},
      {name = "tail", abbr = "wheeltec.tail", offset = 10, size = 1, kind = "const", label = {en = "tail", zh = "帧尾"}, value = 0x7D},
    },
  },
}

-- What each direction's stream carries: the tables its parser frames with.
GEN.UP = {"uplink", "recharge", "ultrasonic"}
GEN.DOWN = {"command"}
-- A command frame's bytes 2-8 are read with the table of its mode (byte 1).
GEN.COMMAND_BY_MODE = {[0] = "command", [1] = "command_recharge", [2] = "command_recharge", [3] = "command_docking", [4] = "command_lights", [15] = "command_buzzer"}
GEN.COMMAND_UNKNOWN_MODE = "command_raw"
-- END GENERATED FIELD TABLES

local RTAC_HEADER = 12 -- u32 s, u32 us, event type, control lines, 2-byte footer
local RTAC_STATUS, RTAC_TX, RTAC_RX, RTAC_LOST = 0x00, 0x01, 0x02, 0x05

-- Lua 5.2 (Wireshark up to 4.2) has bit32; 5.3 and later have the ~ operator.
local bxor = (bit32 and bit32.bxor) or (bit and bit.bxor)
    or load("return function(a, b) return a ~ b end")()

local wheeltec = Proto("wheeltec", "WHEELTEC chassis serial protocol")

wheeltec.prefs.lang = Pref.enum("Language", 1,
    "The language of the frame and field descriptions in the tree",
    {{1, "English", 1}, {2, "中文 (Chinese)", 2}}, false)

-- -- fields ------------------------------------------------------------------------------------

local PF = {} -- display-filter name -> ProtoField
local all_fields = {}

local function protofield(abbr, label, kind, blurb)
    local f
    if kind == "double" then
        f = ProtoField.double(abbr, label, blurb)
    elseif kind == "u8hex" then
        f = ProtoField.uint8(abbr, label, base.HEX, nil, nil, blurb)
    elseif kind == "u8" then
        f = ProtoField.uint8(abbr, label, base.DEC, nil, nil, blurb)
    elseif kind == "i16" then
        f = ProtoField.int16(abbr, label, base.DEC, nil, nil, blurb)
    elseif kind == "u16" then
        f = ProtoField.uint16(abbr, label, base.DEC, nil, nil, blurb)
    elseif kind == "u32" then
        f = ProtoField.uint32(abbr, label, base.HEX, nil, nil, blurb)
    else
        error("wheeltec.lua: no field type " .. tostring(kind))
    end
    PF[abbr] = f
    all_fields[#all_fields + 1] = f
    return f
end

for _, g in ipairs(GEN.FIELDS) do
    protofield(g.abbr, g.label, g.kind, g.blurb)
end

local function own(f)
    all_fields[#all_fields + 1] = f
    return f
end

local f_frame = own(ProtoField.string("wheeltec.frame", "Frame",
    base.ASCII, "The field table the frame is read with: uplink, recharge, ultrasonic, command, "
    .. "command_recharge, command_docking, command_lights, command_buzzer, command_raw"))
local f_direction = own(ProtoField.string("wheeltec.direction", "Direction", base.ASCII,
    "rx: what the chassis sent (read by the host); tx: what it was sent (written by the host)"))
local f_offset = own(ProtoField.uint64("wheeltec.offset", "Stream offset", base.DEC, nil, nil,
    "Offset of the first byte in its direction's byte stream (as decode --json and the "
    .. "exports give it)"))
local f_bcc_ok = own(ProtoField.bool("wheeltec.bcc_ok", "BCC good", base.NONE, nil, nil,
    "1 when the BCC is the XOR of the bytes before it; 0 for a bad frame"))
local f_bcc_expected = own(ProtoField.uint8("wheeltec.bcc_expected", "BCC expected", base.HEX,
    nil, nil, "The XOR of the frame's bytes before its BCC"))
local f_from = own(ProtoField.framenum("wheeltec.from_packet", "Bytes from packet", base.NONE,
    frametype.NONE, nil, "A packet whose bytes this frame or stray run is made of"))
local f_shown_in = own(ProtoField.framenum("wheeltec.shown_in", "Shown in packet", base.NONE,
    frametype.NONE, nil, "The packet where the frame these bytes belong to is shown"))
local f_stray = own(ProtoField.bytes("wheeltec.stray", "Stray bytes", base.NONE,
    "Bytes that belong to no good frame: boot text, noise, broken frames"))
local f_stray_len = own(ProtoField.uint32("wheeltec.stray_len", "Stray byte count", base.DEC))
local f_flush = own(ProtoField.string("wheeltec.flush", "Parser flushed", base.ASCII,
    "Why the bytes held for an unfinished frame were decided here (as the assistant's link "
    .. "decides them)"))
local f_event = own(ProtoField.string("wheeltec.event", "Capture event", base.ASCII,
    "An event of the capture: open, close, lost, reconnected, modem, marker, settings, ..."))
local f_event_text = own(ProtoField.string("wheeltec.event.text", "Marker text", base.UNICODE))
local f_event_reason = own(ProtoField.string("wheeltec.event.reason", "Reason", base.UNICODE))
local f_event_where = own(ProtoField.string("wheeltec.event.port", "Port", base.UNICODE))
local f_event_gap = own(ProtoField.double("wheeltec.event.gap", "Gap (s)",
    "How long the link was lost before it came back"))
local f_event_line = own(ProtoField.string("wheeltec.event.line", "Control line", base.ASCII))
local f_event_on = own(ProtoField.bool("wheeltec.event.on", "Line on", base.NONE))
local f_event_json = own(ProtoField.string("wheeltec.event.json", "Event JSON", base.UNICODE))

wheeltec.fields = all_fields

local ef_bad_bcc = ProtoExpert.new("wheeltec.expert.bad_bcc", "Bad BCC",
    expert.group.CHECKSUM, expert.severity.ERROR)
local ef_stray = ProtoExpert.new("wheeltec.expert.stray", "Stray bytes",
    expert.group.PROTOCOL, expert.severity.WARN)
local ef_lost = ProtoExpert.new("wheeltec.expert.lost", "Link lost",
    expert.group.SEQUENCE, expert.severity.WARN)
local ef_gap = ProtoExpert.new("wheeltec.expert.gap", "Link back after a gap",
    expert.group.SEQUENCE, expert.severity.WARN)
local ef_marker = ProtoExpert.new("wheeltec.expert.marker", "Marker",
    expert.group.COMMENTS_GROUP, expert.severity.COMMENT)
local ef_port = ProtoExpert.new("wheeltec.expert.port", "Port event",
    expert.group.SEQUENCE, expert.severity.CHAT)
local ef_bad_event = ProtoExpert.new("wheeltec.expert.bad_event", "Event not readable",
    expert.group.MALFORMED, expert.severity.WARN)
wheeltec.experts = {ef_bad_bcc, ef_stray, ef_lost, ef_gap, ef_marker, ef_port, ef_bad_event}

-- -- words -------------------------------------------------------------------------------------

local use_zh = false -- the language preference, read once per packet (a read costs)

local function tr(t)
    if t == nil then
        return ""
    end
    return (use_zh and t.zh) or t.en
end

local W = {
    at_offset = {en = "at offset %d", zh = "偏移 %d"},
    bad = {en = "BAD BCC", zh = "BCC 错误"},
    bcc_good = {en = "BCC good", zh = "BCC 正确"},
    bcc_bad = {en = "BCC 0x%02X is wrong: the XOR of the bytes before it is 0x%02X",
               zh = "BCC 0x%02X 错误：其前各字节的异或值为 0x%02X"},
    stray_short = {en = "%d stray", zh = "%d 游离"},
    stray = {en = "%d stray bytes at offset %d (of no frame)",
             zh = "%d 个游离字节，偏移 %d（不属于任何帧）"},
    reassembled = {en = "WHEELTEC %s (reassembled)", zh = "WHEELTEC %s（重组）"},
    stray_tvb = {en = "WHEELTEC stray bytes", zh = "WHEELTEC 游离字节"},
    part_of = {en = "%d bytes of the %s at offset %d, shown in packet %d",
               zh = "%d 字节属于%s（偏移 %d），见第 %d 个分组"},
    waiting = {en = "%d bytes wait for the rest of a frame", zh = "%d 字节等待帧的其余部分"},
    quiet = {en = "the line was quiet for more than 0.25 s", zh = "线路静默超过 0.25 s"},
    flush_event = {en = "the link was lost or the port closed", zh = "连接丢失或端口关闭"},
    raw = {en = "raw", zh = "原始值"},
    -- the labels of the dissector's own fields (a ProtoField's name is fixed when registered:
    -- each item is given its text in the language asked for)
    direction = {en = "Direction: %s (%s)", zh = "方向：%s（%s）"},
    by_host_rx = {en = "read by the host", zh = "主机接收"},
    by_host_tx = {en = "written by the host", zh = "主机发送"},
    offset = {en = "Stream offset: %d", zh = "数据流偏移：%d"},
    bcc_expected = {en = "BCC expected: 0x%02X", zh = "应为 BCC：0x%02X"},
    stray_len = {en = "Stray byte count: %d", zh = "游离字节数：%d"},
    from_packet = {en = "Bytes from packet: %d", zh = "字节来自第 %d 个分组"},
    event_text = {en = "Marker text: %s", zh = "标记文字：%s"},
    event_reason = {en = "Reason: %s", zh = "原因：%s"},
    event_port = {en = "Port: %s", zh = "端口：%s"},
    event_gap = {en = "Gap: %.3f s", zh = "断开时长：%.3f s"},
    event_line = {en = "Control line: %s", zh = "控制线：%s"},
    event_on = {en = "Line on: %s", zh = "线路接通：%s"},
    event_json = {en = "Event JSON: %s", zh = "事件 JSON：%s"},
    rx = {en = "RX", zh = "接收"},
    tx = {en = "TX", zh = "发送"},
}

local function say(key, ...)
    return string.format(tr(W[key]), ...)
end

local function add_side(node, range, item)
    node:add(f_direction, range, item.side, say("direction", item.side, tr(W["by_host_" .. item.side])))
    node:add(f_offset, range, UInt64.new(item.offset), say("offset", item.offset))
end

-- What an event of the capture means, in words.
local EVENT_WORDS = {
    open = {en = "port opened", zh = "端口已打开"},
    close = {en = "port closed", zh = "端口已关闭"},
    lost = {en = "link lost", zh = "连接丢失"},
    reconnected = {en = "link back", zh = "连接恢复"},
    open_failed = {en = "port did not open", zh = "端口未能打开"},
    settings = {en = "line settings changed", zh = "线路参数已更改"},
    modem = {en = "control line changed", zh = "控制线已更改"},
    marker = {en = "marker", zh = "标记"},
}
local GAP_WORDS = {en = "after a gap of %.3f s", zh = "中断 %.3f s 后"}
local ON_OFF = {[true] = {en = "on", zh = "开"}, [false] = {en = "off", zh = "关"}}

-- -- a small JSON reader (the events are flat objects of text, numbers and true/false) ---------

local function utf8_char(code)
    if code < 0x80 then
        return string.char(code)
    elseif code < 0x800 then
        return string.char(0xC0 + math.floor(code / 0x40), 0x80 + code % 0x40)
    elseif code < 0x10000 then
        return string.char(0xE0 + math.floor(code / 0x1000), 0x80 + math.floor(code / 0x40) % 0x40,
            0x80 + code % 0x40)
    end
    return string.char(0xF0 + math.floor(code / 0x40000), 0x80 + math.floor(code / 0x1000) % 0x40,
        0x80 + math.floor(code / 0x40) % 0x40, 0x80 + code % 0x40)
end

local json_null = setmetatable({}, {__tostring = function() return "null" end})

local ESCAPES = {['"'] = '"', ["\\"] = "\\", ["/"] = "/", b = "\b", f = "\f", n = "\n",
                 r = "\r", t = "\t"}

local function json_decode(s)
    local pos = 1
    local value

    local function skip()
        pos = s:find("[^ \t\r\n]", pos) or (#s + 1)
    end

    local function fail(what)
        error(string.format("%s at byte %d", what, pos), 0)
    end

    local function hex4(at)
        local h = s:sub(at, at + 3)
        if not h:match("^%x%x%x%x$") then
            fail("a bad \\u escape")
        end
        return tonumber(h, 16)
    end

    local function text()
        pos = pos + 1
        local out = {}
        while true do
            local j = s:find('["\\]', pos)
            if not j then
                fail("an unterminated string")
            end
            out[#out + 1] = s:sub(pos, j - 1)
            pos = j
            if s:sub(j, j) == '"' then
                pos = j + 1
                return table.concat(out)
            end
            local e = s:sub(j + 1, j + 1)
            if e == "u" then
                local code = hex4(j + 2)
                pos = j + 6
                if code >= 0xD800 and code <= 0xDBFF and s:sub(pos, pos + 1) == "\\u" then
                    local low = hex4(pos + 2)
                    if low >= 0xDC00 and low <= 0xDFFF then
                        code = 0x10000 + (code - 0xD800) * 0x400 + (low - 0xDC00)
                        pos = pos + 6
                    end
                end
                out[#out + 1] = utf8_char(code)
            elseif ESCAPES[e] then
                out[#out + 1] = ESCAPES[e]
                pos = j + 2
            else
                fail("a bad escape")
            end
        end
    end

    local function container(close, item, depth)
        pos = pos + 1
        skip()
        if s:sub(pos, pos) == close then
            pos = pos + 1
            return
        end
        while true do
            item(depth)
            skip()
            local c = s:sub(pos, pos)
            pos = pos + 1
            if c == close then
                return
            elseif c ~= "," then
                fail("a missing comma")
            end
            skip()
        end
    end

    function value(depth)
        if depth > 16 then
            fail("nesting too deep")
        end
        skip()
        local c = s:sub(pos, pos)
        if c == "{" then
            local obj = {}
            container("}", function(d)
                skip()
                if s:sub(pos, pos) ~= '"' then
                    fail("a key that is not text")
                end
                local key = text()
                skip()
                if s:sub(pos, pos) ~= ":" then
                    fail("a missing colon")
                end
                pos = pos + 1
                obj[key] = value(d + 1)
            end, depth)
            return obj
        elseif c == "[" then
            local arr = {}
            container("]", function(d)
                arr[#arr + 1] = value(d + 1)
            end, depth)
            return arr
        elseif c == '"' then
            return text()
        end
        for word, v in pairs({["true"] = true, ["false"] = false, ["null"] = json_null}) do
            if s:sub(pos, pos + #word - 1) == word then
                pos = pos + #word
                return v
            end
        end
        local num = s:match("^-?%d+%.?%d*[eE]?[-+]?%d*", pos)
        if num and tonumber(num) then
            pos = pos + #num
            return tonumber(num)
        end
        fail("no JSON value")
    end

    local obj = value(0)
    skip()
    if pos <= #s then
        fail("text after the object")
    end
    if type(obj) ~= "table" then
        fail("not an object")
    end
    return obj
end

-- -- the stream of one direction ---------------------------------------------------------------

local function new_stream(names, side)
    local framing = {}
    for _, name in ipairs(names) do
        local t = GEN.TABLES[name]
        framing[t.header] = t
    end
    return {
        side = side,
        framing = framing, -- header byte -> the table that frames it
        buf = "", -- the bytes not decided yet
        base = 0, -- stream offset of buf's first byte
        fed = 0, -- bytes fed so far
        segs = {}, -- {abs, len, pkt, pos}: where each byte still needed came in
        bad = {}, -- bad-checksum candidates not decided yet, by offset
        bad_end = 0, -- end of the last bad frame reported (one inside it is part of it)
        last_us = nil, -- time of the last packet of this direction
    }
end

-- The packets (and where in each) the bytes [from, from + n) of the stream came in.
local function parts_of(st, from, n)
    local parts = {}
    for _, s in ipairs(st.segs) do
        local lo = math.max(from, s.abs)
        local hi = math.min(from + n, s.abs + s.len)
        if hi > lo then
            parts[#parts + 1] = {pkt = s.pkt, pos = s.pos + (lo - s.abs), len = hi - lo}
        end
    end
    return parts
end

-- Decide what can be decided: frames, bad frames and stray bytes, in stream order, appended
-- to ``out``.  With ``final`` (a flush), nothing waits for more bytes.
local function scan(st, out, final)
    local buf, base = st.buf, st.base
    local n = #buf
    local p = 1
    local stray_from = nil -- index in buf where the current stray piece starts

    local function close_stray(upto)
        if stray_from then
            local data = buf:sub(stray_from, upto - 1)
            local off = base + stray_from - 1
            out[#out + 1] = {kind = "stray", side = st.side, offset = off, data = data,
                             parts = parts_of(st, off, #data)}
            stray_from = nil
        end
    end

    -- every position before ``upto`` (a stream offset) is decided: the bad candidates that
    -- end there are reported unless a good frame starts inside them or they start inside the
    -- last one reported (parser.py, _reported_bad)
    local function settle(upto)
        while #st.bad > 0 and st.bad[1].stop <= upto do
            local c = table.remove(st.bad, 1)
            if not c.dropped and c.offset >= st.bad_end then
                out[#out + 1] = c
                st.bad_end = c.stop
            end
        end
    end

    while p <= n do
        local abs = base + p - 1
        local t = st.framing[buf:byte(p)]
        local good = false
        if t then
            local len = t.length
            if p + len - 1 <= n then
                if buf:byte(p + len - 1) == t.tail then
                    local x = 0
                    for i = p, p + len - 3 do
                        x = bxor(x, buf:byte(i))
                    end
                    local actual = buf:byte(p + len - 2)
                    local frame = {kind = "frame", side = st.side, framing = t, offset = abs,
                                   data = buf:sub(p, p + len - 1), bcc_ok = x == actual,
                                   expected = x, actual = actual, stop = abs + len,
                                   parts = parts_of(st, abs, len)}
                    if frame.bcc_ok then
                        good = true
                        close_stray(p)
                        for _, c in ipairs(st.bad) do
                            if c.offset < abs and abs < c.stop then
                                c.dropped = true -- runs into a good frame: stray, not a frame
                            end
                        end
                        out[#out + 1] = frame
                        p = p + len
                    else
                        st.bad[#st.bad + 1] = frame
                    end
                end
            elseif not final then
                break -- the rest of this candidate has not arrived
            end
        end
        if not good then
            stray_from = stray_from or p
            p = p + 1
        end
        settle(base + p - 1)
    end
    close_stray(p)
    if final then
        settle(math.huge)
    end
    st.buf = buf:sub(p)
    st.base = base + p - 1
    -- forget where bytes came in that nothing will ask about again
    local keep = st.base
    if #st.bad > 0 then
        keep = math.min(keep, st.bad[1].offset)
    end
    local first = 1
    while first <= #st.segs and st.segs[first].abs + st.segs[first].len <= keep do
        first = first + 1
    end
    if first > 1 then
        local segs = {}
        for i = first, #st.segs do
            segs[#segs + 1] = st.segs[i]
        end
        st.segs = segs
    end
end

local function feed(st, out, data, pkt, pos)
    if #data == 0 then
        return
    end
    st.segs[#st.segs + 1] = {abs = st.fed, len = #data, pkt = pkt, pos = pos}
    st.fed = st.fed + #data
    st.buf = st.buf .. data
    scan(st, out, false)
end

local function holding(st)
    return #st.buf > 0 or #st.bad > 0
end

local function flush(st, out, why)
    if not holding(st) then
        return
    end
    out[#out + 1] = {kind = "flush", why = why, side = st.side}
    scan(st, out, true)
end

-- -- reading a frame's fields ------------------------------------------------------------------

local function raw_value(data, f)
    local o = f.offset + 1
    if f.size == 1 then
        return data:byte(o)
    end
    local v = 0
    for i = o, o + f.size - 1 do
        v = v * 256 + data:byte(i)
    end
    if f.kind == "i16" and v >= 0x8000 then
        v = v - 0x10000
    end
    return v
end

-- The table a frame's bytes are read with: its own, or for a command the one of its mode.
local function decoding_table(frame)
    local t = frame.framing
    if t.direction ~= "down" then
        return t
    end
    local mode = frame.data:byte(2)
    return GEN.TABLES[GEN.COMMAND_BY_MODE[mode] or GEN.COMMAND_UNKNOWN_MODE]
end

local function meaning(f, raw)
    if f.meanings and f.meanings[raw] then
        return tr(f.meanings[raw])
    end
    if f.other then
        return tr(f.other)
    end
    return nil
end

local function num(v)
    return string.format("%.10g", v)
end

-- -- per packet: what its first dissection decided, kept for the next ones ---------------------

local streams -- [RTAC_RX] and [RTAC_TX]: the two directions
local decided -- packet number -> the items that packet decided (frames, strays, events)
local later -- packet number -> its bytes that went into items decided in a later packet

function wheeltec.init()
    streams = {[RTAC_RX] = new_stream(GEN.UP, "rx"), [RTAC_TX] = new_stream(GEN.DOWN, "tx")}
    decided = {}
    later = {}
end

local function note_parts(item, pkt)
    for _, part in ipairs(item.parts or {}) do
        if part.pkt ~= pkt then
            local list = later[part.pkt] or {}
            later[part.pkt] = list
            list[#list + 1] = {pos = part.pos, len = part.len, item = item, shown_in = pkt}
        end
    end
end

local function first_pass(tvb, pinfo)
    local out = {}
    local pkt = pinfo.number
    local kind = tvb(8, 1):uint()
    local now_us = math.floor(pinfo.abs_ts * 1e6 + 0.5)
    local st = streams[kind]
    if st then
        if st.last_us and now_us - st.last_us > GEN.IDLE_FLUSH_US then
            flush(st, out, "quiet")
        end
        st.last_us = now_us
        feed(st, out, tvb:raw(RTAC_HEADER), pkt, RTAC_HEADER)
    elseif kind == RTAC_STATUS or kind == RTAC_LOST then
        local event = {kind = "event", rtac = kind}
        if tvb:len() > RTAC_HEADER then
            event.json = tvb:raw(RTAC_HEADER)
            local ok, obj = pcall(json_decode, event.json)
            if ok then
                event.obj = obj
            else
                event.error = obj
            end
        end
        local name = event.obj and event.obj.event
        if name == nil and not event.json then -- an export from before events had payloads
            name = (kind == RTAC_LOST) and "lost" or "modem"
        end
        event.name = name
        if name == "lost" or name == "close" then
            for _, side in ipairs({RTAC_RX, RTAC_TX}) do
                flush(streams[side], out, "event")
            end
        end
        out[#out + 1] = event
    end
    for _, item in ipairs(out) do
        note_parts(item, pkt)
    end
    return out
end

-- -- the tree ----------------------------------------------------------------------------------

-- The range of a frame or stray run: in this packet when all of it came here, else in a tvb
-- of its own (the reassembled bytes).
local function item_range(tvb, item, pkt, title)
    local parts = item.parts
    if #parts == 1 and parts[1].pkt == pkt then
        return tvb(parts[1].pos, parts[1].len)
    end
    return ByteArray.new(item.data, true):tvb(title)()
end

local function add_from(tree, item, pkt)
    if #item.parts == 1 and item.parts[1].pkt == pkt then
        return
    end
    local seen = {}
    for _, part in ipairs(item.parts) do
        if not seen[part.pkt] then
            seen[part.pkt] = true
            tree:add(f_from, part.pkt, say("from_packet", part.pkt))
        end
    end
end

local function add_field(tree, range, f, raw)
    local pf = PF[f.abbr]
    local r = range(f.offset, f.size)
    local label = tr(f.label)
    if f.kind == "const" or f.kind == "bcc" then
        return tree:add(pf, r, raw, string.format("%s: 0x%02X", label, raw))
    end
    local text
    if f.divisor then
        local si = raw / f.divisor
        -- the tree shows the pane's decimals (one step of the field); the field's value, for
        -- filters and columns, keeps every digit
        text = string.format("%s: %." .. f.decimals .. "f %s (%s %d %s)", label, si, f.unit,
            tr(W.raw), raw, f.raw_unit)
        return tree:add(pf, r, si, text)
    end
    text = string.format("%s: %d", label, raw)
    if f.kind == "u32" then
        text = string.format("%s: 0x%08X", label, raw)
    end
    local m = meaning(f, raw)
    if m then
        text = text .. " (" .. m .. ")"
    end
    return tree:add(pf, r, raw, text)
end

local function summary(frame, t)
    if t.direction == "down" then
        local bits = {}
        for _, f in ipairs(t.fields) do
            if f.divisor then
                bits[#bits + 1] = string.format("%s=%s", f.name, num(raw_value(frame.data, f) / f.divisor))
            end
        end
        if #bits > 0 then
            return t.name .. " " .. table.concat(bits, " ")
        end
    end
    return t.name
end

local function add_frame(root, tvb, frame, pkt)
    local t = decoding_table(frame)
    local range = item_range(tvb, frame, pkt, say("reassembled", tr(t.label)))
    local title = string.format("%s, %s", tr(t.label), say("at_offset", frame.offset))
    if not frame.bcc_ok then
        title = title .. " [" .. tr(W.bad) .. "]"
    end
    local node = root:add(f_frame, range, t.name, title)
    add_side(node, range, frame)
    add_from(node, frame, pkt)
    for _, f in ipairs(t.fields) do
        local raw = raw_value(frame.data, f)
        local item = add_field(node, range, f, raw)
        if f.kind == "bcc" then
            local r = range(f.offset, f.size)
            item:add(f_bcc_ok, r, frame.bcc_ok, frame.bcc_ok and tr(W.bcc_good)
                or say("bcc_bad", frame.actual, frame.expected))
            if not frame.bcc_ok then
                item:add(f_bcc_expected, r, frame.expected, say("bcc_expected", frame.expected))
                item:add_proto_expert_info(ef_bad_bcc, say("bcc_bad", frame.actual, frame.expected))
            end
        end
    end
    return summary(frame, t) .. (frame.bcc_ok and "" or " [" .. tr(W.bad) .. "]")
end

local function add_stray(root, tvb, stray, pkt)
    local range = item_range(tvb, stray, pkt, tr(W.stray_tvb))
    local text = say("stray", #stray.data, stray.offset)
    local node = root:add(f_stray, range)
    node:set_text(text)
    add_side(node, range, stray)
    node:add(f_stray_len, range, #stray.data, say("stray_len", #stray.data))
    add_from(node, stray, pkt)
    node:add_proto_expert_info(ef_stray, text)
    return say("stray_short", #stray.data)
end

local function event_text(event)
    local obj = event.obj or {}
    local name = event.name or "?"
    local text = EVENT_WORDS[name] and tr(EVENT_WORDS[name]) or name
    if name == "marker" and obj.text then
        text = text .. ": " .. tostring(obj.text)
    elseif name == "reconnected" and type(obj.gap_s) == "number" then
        text = text .. " " .. string.format(tr(GAP_WORDS), obj.gap_s)
    elseif name == "modem" and obj.line then
        text = text .. ": " .. string.upper(tostring(obj.line)) .. " " .. tr(ON_OFF[obj.on == true])
    elseif name == "settings" and obj.settings then
        text = text .. ": " .. tostring(obj.settings)
    end
    local where = obj.device or obj.url
    if (name == "open" or name == "reconnected") and type(where) == "string" then
        text = text .. " (" .. where .. ")"
    end
    if type(obj.reason) == "string" and obj.reason ~= "" and name ~= "settings" then
        text = text .. ": " .. obj.reason
    end
    return text
end

local function add_event(root, tvb, event)
    local range = tvb:len() > RTAC_HEADER and tvb(RTAC_HEADER) or tvb(8, 1)
    local text = event_text(event)
    local node = root:add(f_event, range, event.name or "", text)
    local obj = event.obj or {}
    if type(obj.text) == "string" then
        node:add(f_event_text, range, obj.text, say("event_text", obj.text))
    end
    if type(obj.reason) == "string" then
        node:add(f_event_reason, range, obj.reason, say("event_reason", obj.reason))
    end
    local where = obj.device or obj.url
    if type(where) == "string" then
        node:add(f_event_where, range, where, say("event_port", where))
    end
    if type(obj.gap_s) == "number" then
        node:add(f_event_gap, range, obj.gap_s, say("event_gap", obj.gap_s))
    end
    if type(obj.line) == "string" then
        node:add(f_event_line, range, obj.line, say("event_line", obj.line))
    end
    if type(obj.on) == "boolean" then
        node:add(f_event_on, range, obj.on, say("event_on", tr(ON_OFF[obj.on])))
    end
    if event.json then
        node:add(f_event_json, range, event.json, say("event_json", event.json))
    end
    if event.error then
        node:add_proto_expert_info(ef_bad_event, tostring(event.error))
    elseif event.name == "marker" then
        node:add_proto_expert_info(ef_marker, text)
    elseif event.name == "lost" then
        node:add_proto_expert_info(ef_lost, text)
    elseif event.name == "reconnected" then
        node:add_proto_expert_info(ef_gap, text)
    elseif event.name ~= "modem" then
        node:add_proto_expert_info(ef_port, text)
    end
    return text
end

local function add_later(root, tvb, parts)
    for _, part in ipairs(parts) do
        local item = part.item
        local what = item.kind == "stray" and tr(W.stray_tvb) or tr(decoding_table(item).label)
        local node = root:add(f_shown_in, tvb(part.pos, part.len), part.shown_in,
            say("part_of", part.len, what, item.offset, part.shown_in))
        node:add(f_offset, tvb(part.pos, part.len), UInt64.new(item.offset), say("offset", item.offset))
    end
end

local rtacser -- Wireshark's dissector of the RTAC header, found on first use

function wheeltec.dissector(tvb, pinfo, tree)
    if tvb:len() < RTAC_HEADER then
        return 0
    end
    rtacser = rtacser or Dissector.get("rtacser")
    rtacser:call(tvb(0, RTAC_HEADER):tvb(), pinfo, tree)
    use_zh = wheeltec.prefs.lang == 2
    if not streams then
        wheeltec.init()
    end
    local pkt = pinfo.number
    local items = decided[pkt]
    if items == nil then
        items = first_pass(tvb, pinfo)
        decided[pkt] = items
    end
    pinfo.cols.protocol = "WHEELTEC"
    local root = tree:add(wheeltec, tvb:len() > RTAC_HEADER and tvb(RTAC_HEADER) or tvb())
    local kind = tvb(8, 1):uint()
    local info = {}
    for _, item in ipairs(items) do
        if item.kind == "frame" then
            info[#info + 1] = add_frame(root, tvb, item, pkt)
        elseif item.kind == "stray" then
            info[#info + 1] = add_stray(root, tvb, item, pkt)
        elseif item.kind == "flush" then
            root:add(f_flush, tvb(8, 1), item.why,
                string.format("%s: %s", tr(W[item.side]), item.why == "quiet" and tr(W.quiet)
                    or tr(W.flush_event)))
        elseif item.kind == "event" then
            info[#info + 1] = add_event(root, tvb, item)
        end
    end
    if later[pkt] then
        add_later(root, tvb, later[pkt])
    end
    local side = (kind == RTAC_RX and tr(W.rx)) or (kind == RTAC_TX and tr(W.tx)) or nil
    if #info == 0 and side and tvb:len() > RTAC_HEADER then
        info[1] = say("waiting", tvb:len() - RTAC_HEADER)
    end
    pinfo.cols.info = (side and side .. ": " or "") .. table.concat(info, ", ")
    return tvb:len()
end

-- Our pcap's packets are RTAC serial-line ones: this dissector reads them, handing the
-- 12-byte RTAC header to Wireshark's own rtacser dissector (rtacser has no table that would
-- call a payload dissector without a Decode As).
DissectorTable.get("wtap_encap"):add(wtap_encaps.RTAC_SERIAL, wheeltec)
