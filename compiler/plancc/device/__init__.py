"""The controller board seen from the host: the serial link, the upload protocol (docs/protocol.md)."""
