"""sim:// and replay:// open once the program's entry point has registered them, and the link
beneath knows neither: importing it loads neither the simulator nor the capture files."""
from __future__ import annotations

import subprocess
import sys

SCRIPT = """
import sys
from assistant.link import LineSettings, PortOpenError, open_port
print('loaded with the link:', 'assistant.sim' in sys.modules, 'assistant.capture' in sys.modules)
try:
    open_port(LineSettings('sim://diff'))
except PortOpenError as e:
    print('before:', e.reason, str(e).splitlines()[0])
from assistant import url_schemes
url_schemes.register()
url_schemes.register()  # twice: still one entry each
port = open_port(LineSettings('sim://mec'))
print('after:', port.is_open, type(port).__module__)
port.close()
import serial
print('entries:', serial.protocol_handler_packages.count('assistant.sim'),
      serial.protocol_handler_packages.count('assistant.capture'))
"""


def run(code: str) -> list[str]:
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    return result.stdout.splitlines()


def test_the_link_opens_sim_urls_only_once_they_are_registered_from_the_top():
    out = run(SCRIPT)
    assert out[0] == "loaded with the link: False False"
    assert out[1].startswith("before: url could not open sim://diff: 'sim://' is not a kind of "
                             "port this program opens")
    assert out[2] == "after: True assistant.sim.protocol_sim"
    assert out[3] == "entries: 1 1"


def test_the_command_line_registers_them_before_a_port_opens():
    out = run("from assistant.cli import main\n"
              "raise SystemExit(main(['send', 'sim://diff', '--vx', '0.1', '--duration', '0.2']))")
    assert out  # it drove the simulated chassis: the scheme was known (else exit 3, no output)
