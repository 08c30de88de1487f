"""The window's widgets.  They talk to ``assistant.link`` and ``assistant.session`` types, never
to pyserial."""
