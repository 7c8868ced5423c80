/* URDF reader (libxml2). */
#include "quamo/robot.h"

#include <string.h>

quamo_err quamo_robot_parse(quamo_robot *robot, const char *xml, size_t size, const char *where)
{
    (void)xml;
    (void)size;
    memset(robot, 0, sizeof *robot);
    return quamo_fail(QUAMO_ERR_UNSUPPORTED, "%s: the URDF reader is not written yet",
                      where ? where : "<string>");
}

quamo_err quamo_robot_load(quamo_robot *robot, const char *urdf_path)
{
    return quamo_robot_parse(robot, "", 0, urdf_path);
}
