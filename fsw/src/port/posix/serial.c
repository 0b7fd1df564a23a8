/* POSIX serial port in raw mode (termios). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include "port/posix/serial.h"

static speed_t baud_code(uint32_t baud)
{
    switch (baud) {
    case 9600u: return B9600;
    case 19200u: return B19200;
    case 38400u: return B38400;
    case 57600u: return B57600;
    case 115200u: return B115200;
    case 230400u: return B230400;
    default: return B0;
    }
}

int hda_serial_open(const char *path, uint32_t baud)
{
    struct termios t;
    int fd = open(path, O_RDWR | O_NOCTTY);
    if (fd < 0) {
        return -1;
    }
    if (tcgetattr(fd, &t) == 0) {
        t.c_iflag &= (tcflag_t) ~(IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL | IXON | IXOFF);
        t.c_oflag &= (tcflag_t) ~OPOST;
        t.c_lflag &= (tcflag_t) ~(ECHO | ECHONL | ICANON | ISIG | IEXTEN);
        t.c_cflag &= (tcflag_t) ~(CSIZE | PARENB | CSTOPB);
        t.c_cflag |= (tcflag_t)(CS8 | CREAD | CLOCAL);
        t.c_cc[VMIN] = 1;
        t.c_cc[VTIME] = 0;
        if (baud_code(baud) != B0) {
            (void)cfsetispeed(&t, baud_code(baud));
            (void)cfsetospeed(&t, baud_code(baud));
        }
        if (tcsetattr(fd, TCSANOW, &t) != 0) {
            (void)close(fd);
            return -1;
        }
    }
    return fd;
}

int hda_serial_write_all(int fd, const uint8_t *data, size_t n)
{
    size_t off = 0;
    while (off < n) {
        ssize_t w = write(fd, data + off, n - off);
        if (w > 0) {
            off += (size_t)w;
        } else if (w < 0 && (errno == EINTR)) {
            continue;
        } else if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
            struct pollfd p;
            p.fd = fd;
            p.events = POLLOUT;
            p.revents = 0;
            (void)poll(&p, 1, 100);
        } else {
            return -1;
        }
    }
    return 0;
}

void hda_serial_close(int fd)
{
    if (fd >= 0) {
        (void)close(fd);
    }
}
