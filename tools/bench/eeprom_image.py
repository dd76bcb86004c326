#!/usr/bin/env python3
"""Write a 1 KB EEPROM image with PLAN.bin stored in plan slot 0 (the layout
of firmware/store.h), so a benchmark can boot the firmware with a plan.

    eeprom_image.py PLAN.bin OUT.bin
"""
import binascii
import struct
import sys

plan = open(sys.argv[1], "rb").read()
img = bytearray(b"\xff" * 1024)
img[0:len(plan)] = plan
pid = struct.unpack_from("<I", plan, len(plan) - 4)[0]
meta = bytes([0xA5, 0]) + struct.pack("<HHI", 1, len(plan), pid)
meta += struct.pack("<H", binascii.crc_hqx(meta, 0xFFFF))
img[896:896 + 12] = meta
open(sys.argv[2], "wb").write(img)
