"""pyserial URL handler `hdafd://<fd>`: a serial port object over an already-open file
descriptor (the master side of our pseudo-terminal), so python-can's slcan interface can
run on the pty pair created with os.openpty() without a second device path.
Registered by sil.flight.link.client (serial.protocol_handler_packages += ["sil.flight.link"])."""
import os

from serial import serialposix


class Serial(serialposix.Serial):
    def open(self):
        if self._port is None:
            raise serialposix.SerialException("port must be configured before it can be used")
        url = str(self.portstr)
        fd = int(url.split("://", 1)[1].split("?", 1)[0])
        self.fd = os.dup(fd)
        self.pipe_abort_read_r, self.pipe_abort_read_w = os.pipe()
        self.pipe_abort_write_r, self.pipe_abort_write_w = os.pipe()
        self.is_open = True

    def _reconfigure_port(self, force_update=False):
        # The line settings belong to the slave side (hda_fsw sets it raw); leave them alone.
        pass

    def flush(self):
        # tcdrain() on a pty master may wait for the slave; the bytes are in the kernel already.
        pass

    def _update_dtr_state(self):
        pass

    def _update_rts_state(self):
        pass
