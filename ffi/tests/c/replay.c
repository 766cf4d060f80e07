/* Replays a recorded drive through the itpms C ABI: reads ItpmsSample records from the file
 * given as argv[1], feeds them to a supervisor with the default detector set, takes a
 * snapshot after the tick given as argv[2] and restores it into a new supervisor (as an ECU
 * does over an ignition cycle), and prints one line per diagnosis change:
 * "TIME LAMP MALFUNCTION KIND WHEELS". */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "itpms.h"

static int fail(const char *what, ItpmsStatus status) {
    fprintf(stderr, "%s: status %d: %s\n", what, (int)status, itpms_last_error());
    return 1;
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: replay SAMPLES.bin SNAPSHOT_TICK\n");
        return 2;
    }
    FILE *f = fopen(argv[1], "rb");
    if (!f) {
        perror(argv[1]);
        return 1;
    }
    long snapshot_tick = atol(argv[2]);
    ItpmsSupervisor *s = NULL;
    ItpmsStatus st = itpms_supervisor_new(NULL, 0, &s);
    if (st != ItpmsStatus_Ok) return fail("itpms_supervisor_new", st);

    /* A bad configuration is refused with a message naming the problem. */
    const char *bad = "[[detector]]\ntype = \"no-such-detector\"\n";
    ItpmsSupervisor *none = NULL;
    st = itpms_supervisor_new((const uint8_t *)bad, strlen(bad), &none);
    if (st != ItpmsStatus_BadConfig || strstr(itpms_last_error(), "no-such-detector") == NULL) {
        fprintf(stderr, "a bad configuration was not refused properly\n");
        return 1;
    }

    ItpmsSample sample;
    ItpmsDiagnosis d, last;
    memset(&last, 0, sizeof last);
    long tick = 0;
    int printed = 0;
    while (fread(&sample, sizeof sample, 1, f) == 1) {
        st = itpms_supervisor_update(s, &sample, &d);
        if (st != ItpmsStatus_Ok) return fail("itpms_supervisor_update", st);
        if (tick == 0 || d.tell_tale != last.tell_tale || d.malfunction != last.malfunction ||
            d.kind != last.kind || d.wheels != last.wheels) {
            printf("%.6f %u %u %u %u\n", d.time_s, d.tell_tale, d.malfunction, d.kind, d.wheels);
            printed++;
        }
        last = d;
        if (tick == snapshot_tick) {
            size_t len = 0;
            st = itpms_supervisor_snapshot(s, NULL, 0, &len);
            if (st != ItpmsStatus_BufferTooSmall) return fail("snapshot size", st);
            uint8_t *buf = malloc(len);
            st = itpms_supervisor_snapshot(s, buf, len, &len);
            if (st != ItpmsStatus_Ok) return fail("itpms_supervisor_snapshot", st);
            itpms_supervisor_free(s);
            s = NULL;
            st = itpms_supervisor_new(NULL, 0, &s);
            if (st != ItpmsStatus_Ok) return fail("itpms_supervisor_new", st);
            /* A truncated snapshot is refused and leaves the supervisor as it was. */
            if (itpms_supervisor_restore(s, buf, len - 1) != ItpmsStatus_BadSnapshot) {
                fprintf(stderr, "a truncated snapshot was accepted\n");
                return 1;
            }
            st = itpms_supervisor_restore(s, buf, len);
            if (st != ItpmsStatus_Ok) return fail("itpms_supervisor_restore", st);
            free(buf);
        }
        tick++;
    }
    fclose(f);
    itpms_supervisor_free(s);
    fprintf(stderr, "%ld samples, %d lines\n", tick, printed);
    return 0;
}
