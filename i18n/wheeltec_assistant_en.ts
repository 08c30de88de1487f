<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE TS>
<TS version="2.1" language="en">
<context>
    <name>HexLogView</name>
    <message numerus="yes">
        <source>↓ %n new line(s)</source>
        <translation>
            <numerusform>↓ %n new line</numerusform>
            <numerusform>↓ %n new lines</numerusform>
        </translation>
    </message>
</context>
<context>
    <name>ReceivePane</name>
    <message numerus="yes">
        <source>Paused: %n new line(s) waiting</source>
        <translation>
            <numerusform>Paused: %n new line waiting</numerusform>
            <numerusform>Paused: %n new lines waiting</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>%n line(s) fell out of the scrollback while paused</source>
        <translation>
            <numerusform>%n line fell out of the scrollback while paused</numerusform>
            <numerusform>%n lines fell out of the scrollback while paused</numerusform>
        </translation>
    </message>
</context>
</TS>
