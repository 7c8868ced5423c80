/* The C side of the libcamera source: listing, and the capture time from the sensor's
 * timestamp. The C++ stays in libcamera_shim.cpp. */
#include "libcamera_shim.h"
#include "quamo/image.h"

int quamo_image_list_cameras(char *out, size_t size)
{
    char err[256] = "";
    int n = quamo_lc_list(out, size, err, sizeof err);
    if (n < 0) quamo_fail(QUAMO_ERR_IO, "libcamera: %s", err);
    return n;
}
