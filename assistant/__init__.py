"""WHEELTEC Serial Assistant: debug and verify WHEELTEC robot chassis over their serial port."""
__version__ = "0.1.0"
