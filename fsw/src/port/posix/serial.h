/* POSIX serial port: open a tty (or pseudo-terminal slave) in raw mode. */
#ifndef HDA_PORT_SERIAL_H
#define HDA_PORT_SERIAL_H

#include <stddef.h>
#include <stdint.h>

/** Open path read/write, raw 8N1, no flow control; baud 0 = leave the rate. Returns fd or -1. */
int hda_serial_open(const char *path, uint32_t baud);
/** Write all n bytes (waits for the line to accept them). 0 on success, -1 on error. */
int hda_serial_write_all(int fd, const uint8_t *data, size_t n);
void hda_serial_close(int fd);

#endif
