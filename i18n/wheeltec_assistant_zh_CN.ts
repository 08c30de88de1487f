<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE TS>
<TS version="2.1" language="zh_CN">
<context>
    <name>DrivePanel</name>
    <message>
        <source>Differential (diff)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Ackermann (akm)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Mecanum (mec)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Omni, 3 wheels (omni)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Four-wheel drive (4wd)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Chassis:</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>The car model the firmware was built for: it decides which axes move the robot</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Armed</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Nothing on this panel moves the robot until it is armed (only while a port is open).
Keys while armed: W/S forward/back, A/D turn left/right, Q/E strafe (mecanum, omni).
Space or Esc stops and disarms.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Hold to drive</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>On: the robot moves only while a slider or a key is held, and stops when it is released or the window loses focus.
Off: the sliders and boxes keep their value and the command is re-sent until you stop it.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Velocity</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>X forward (m/s)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Y left (m/s)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Z turn left (rad/s)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Sideways speed: only mecanum and omni chassis</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Yaw rate, + = counter-clockwise seen from above. On an Ackermann chassis the firmware turns it into a steering angle.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Limits</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Max speed:</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Max turn:</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Keys drive at:</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source> m/s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source> rad/s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source> %</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>A held key drives at this share of the limits</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Keys while armed: W/S forward/back, A/D turn left/right, Q/E strafe (mecanum, omni). Space or Esc: stop.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Clamps X and Y from every input; the firmware itself clamps at 3.5 m/s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Clamps Z from every input; the firmware itself clamps at 3.5 rad/s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>STOP  (Space / Esc)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Send zero now and disarm. Space and Esc do the same anywhere in the window.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>no port open: nothing is sent</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>stopped</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>streaming at {rate:g} Hz</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>The exact 11-byte command frame (BCC and tail included) the link is sending</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Front wheels straight</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>left</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>right</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Steering {angle:.1f}° {side}, turning radius {radius:.2f} m</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Beyond the {limit:.0f}° steering limit: the firmware clamps the wheels to {limit:.0f}°, a {radius:.2f} m radius, turning at {actual:.2f} rad/s instead of {asked:.2f}.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>A turn without forward speed does nothing on an Ackermann chassis: it has no turning circle. Add some X.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Open a port to drive.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>The chassis reports flag_stop = {value}: its firmware holds the motors and it will not move whatever is sent. On C50X boards: the battery is below 20 V, the enable (e-stop) switch is off, or the power-on self-check failed; S-series boards also stop on a drive fault.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>After power-on the chassis ignores commands for about 12 s and then drives itself forward briefly as a self-test. If it was just switched on, wait.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>flag_stop is 0 again: the motors are enabled.</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>LineSettingsPopup</name>
    <message>
        <source>Data bits:</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Parity:</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Stop bits:</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Flow control:</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Modem lines:</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>None</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Even</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Odd</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Mark</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Space</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Hardware (RTS/CTS)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Software (XON/XOFF)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>On WHEELTEC boards with one-click flashing, DTR and RTS are wired to reset and boot the microcontroller. They are set when the port opens (DTR on, RTS off, as the vendor&apos;s ROS driver holds them) and changed only when you change them here.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>DTR on</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>RTS on</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Data bits, parity, stop bits and flow control apply the next time the port opens. DTR and RTS change at once while it is open.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Defaults (8N1, DTR on, RTS off)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>no flow control</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>DTR off</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>RTS off</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>LinkQuality</name>
    <message>
        <source>Link quality</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Frames/s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Arrival jitter</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Bad checksums</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Stray bytes</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Gaps</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Last frame</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>How far frame arrivals stray from a steady clock fitted to them, measured on this computer: a frame waits in the serial buffer until it is read, so the read interval limits the resolution.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source> (clock %1 Hz)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>%1 B</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>none yet</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>%1 s ago</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>MainWindow</name>
    <message>
        <source>WHEELTEC Serial Assistant</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Traffic</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Plots</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Path</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Drive</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;File</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Quit</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;View</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Language</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Help</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;About</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>About</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&lt;b&gt;WHEELTEC Serial Assistant&lt;/b&gt; {version}&lt;br&gt;Decodes, drives and plots WHEELTEC robot chassis over their serial port.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>%1 frames/s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>%1 B/s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>bad BCC: %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>stray: %1 B</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>no frame yet</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>last frame %1 s ago</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>sent: %1</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>OdometryView</name>
    <message>
        <source>Reset</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Put the robot back at the origin and clear the path</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>y (m, left)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>x (m, forward at the start)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>x %1 m   y %2 m   θ %3°   distance %4 m</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>PlotsPanel</name>
    <message>
        <source>Velocity</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Acceleration</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Angular rate</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Battery</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>%1 (command)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Window:</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>%1 min</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>%1 s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Resume</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Pause</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Freeze the plots; data is still recorded</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Export PNG</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Time (s before the newest sample)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>cursor: %1 s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Export plot as PNG</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>PNG images (*.png)</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>PortBar</name>
    <message>
        <source>the baud rate must be a positive whole number, got {text!r}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Closed</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Open failed</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Opening…</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Open</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Lost</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Reconnecting…</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{reason} on {device}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Close</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Port:</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>port, e.g. COM7 or /dev/ttyUSB0</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Baud:</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Settings…</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Auto-reconnect</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>When the port goes away (cable pulled, board reset), wait for the same USB adapter to come back, even under a new name, and reopen it. Applies the next time the port opens.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>★ {device} → {target} (WHEELTEC controller)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>★ {device} (WHEELTEC controller)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>★ {device} — {adapter} (likely chassis)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{device} — {description}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>link to {target} (the vendor&apos;s udev rule)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>USB {vid:04x}:{pid:04x}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>, serial {serial}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>, at {location}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{adapter} is a USB-serial bridge WHEELTEC boards carry</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Simulated chassis ({model})</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>differential drive</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Ackermann steering</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>mecanum wheels</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>three omni wheels</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>four-wheel drive</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{url}: a {kind} chassis simulated in this program; no robot needed. Parameters can be typed, e.g. {url}?rate=50</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Pick a port, or type a device path or URL: COM7, /dev/ttyACM0, socket://127.0.0.1:5000, loop://, sim://mec?rate=50. Enter opens it.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{text!r} is not a baud rate: type a positive whole number, e.g. 115200</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Baud rate: WHEELTEC chassis use 115200; some boards 921600. Type any other rate.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Not a baud rate: type a positive whole number, e.g. 115200</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Line settings: {summary}. Data bits, parity, stop bits and flow control apply the next time the port opens.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Close the port (the chassis is sent zero velocity first)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Open the port</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Fix the baud rate first</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>ReceivePane</name>
    <message>
        <source>Resume</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Pause</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Pause the display; traffic is still counted and kept</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Clear</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Copy</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Copy the selected lines as text (Ctrl+C)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Timestamps</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Follow</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Keep the newest line in view</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>WHEELTEC frames</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Text (UTF-8)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Text (GBK)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>✗ BCC 0x{actual:02X}, expected 0x{expected:02X}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>link lost for {seconds} s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Field</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Bytes</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Raw</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Value</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Meaning</source>
        <translation type="unfinished"></translation>
    </message>
    <message numerus="yes">
        <source>Paused: %n new line(s) waiting</source>
        <translation type="unfinished">
            <numerusform></numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>%n line(s) fell out of the scrollback while paused</source>
        <translation type="unfinished">
            <numerusform></numerusform>
        </translation>
    </message>
    <message>
        <source>stray byte {offset}: 0x{value:02X} &apos;{char}&apos; (belongs to no frame)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>stray bytes</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>sent bytes</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>gap</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>bad frame</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>SendPane</name>
    <message>
        <source>Open a port first.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>WHEELTEC frame (auto BCC)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Raw hex</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Text</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>WHEELTEC frame: type the 9 bytes of a command frame, the BCC and the 7D tail are added (or type all 11 and they are checked).
Raw hex: any bytes, sent as typed.
Text: characters with a line ending.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>No line ending</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Send</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Send every</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source> ms</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>The last {limit} distinct payloads sent; pick one to put it back in the box</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Save…</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Save the entry as a quick-send button</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>History</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Quick send</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Repeat stopped: the link closed.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Sent {bytes}.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Stop</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>vx 100 mm/s (manual example)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>7B 00 00 00 64 00 00 00 00   (9 bytes: BCC and 7D are added)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>any bytes, e.g. 7B 00 00 00 00 00 00 00 00 7B 7D</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>text to send</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Repeat stopped: the entry is not valid.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>The entry is not valid: nothing can be sent.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Type something to send.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Send these {bytes} (Enter)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Send the entry again and again at this interval; it stops when the entry becomes invalid or the link closes</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>… ({bytes} in all)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>1 byte</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{n} bytes</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>text in {encoding}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Open a port first: nothing was sent.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Repeat stopped.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Sent {count} times.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{count} sent</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Remove “{name}”</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Save quick-send</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Name of the button:</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>compose</name>
    <message>
        <source>a command frame starts with {header:02X}; you typed {byte:02X} at column {column}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>BCC 0x{bcc:02X} and tail {tail:02X} appended</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>the tail must be {tail:02X}; you typed {byte:02X} at column {column}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>BCC 0x{typed:02X} at column {column} should be 0x{bcc:02X} (XOR of bytes 0–8); type just 9 bytes to have it added</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>BCC 0x{bcc:02X} and tail {tail:02X} checked</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>a command frame is {body} bytes before its BCC (or {whole} with BCC and tail); you typed {count}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>sent exactly as typed</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>sent exactly as typed; as a command frame its BCC should be 0x{bcc:02X}, so the chassis will drop it</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{char} (U+{code:04X}) at column {column} cannot be written in {encoding}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{ending} appended</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>hex</name>
    <message>
        <source>line {line}, column {column}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>column {column}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&apos;0x&apos; at {where} has no digits after it</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{char} at {where} is not a hex digit</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&apos;{token}&apos; at {where} has an odd number of hex digits ({count}); write each byte as two digits</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>link</name>
    <message>
        <source>{line} on</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{line} off</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>the port went away ({error})</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>waiting for the same device to come back</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>waiting for the same device ({device}) to come back</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>reconnected after {seconds:.1f} s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>closed</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{url} does not exist: is the cable plugged in and the board powered? (pick the port again from the list)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{url} is busy: another program (a ROS driver, another serial tool) has it open; close that program first</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{url} is in use by another program (Windows: access denied); close that program first</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>permission denied on {url}: your user is not in the &apos;dialout&apos; group. Fix: sudo usermod -aG dialout {user} , then log out and back in</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>{url} refused the line settings: {error}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>could not open {url}: {error}</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>this port has no modem lines ({line} not set)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>could not set {line}: {error}</source>
        <translation type="unfinished"></translation>
    </message>
</context>
</TS>
