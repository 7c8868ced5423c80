/* msg_internal.h — helpers shared by the msg floor's protobuf-c reflection code (msg_json.c,
 * msg_diff.c); not part of the public API. */
#ifndef QUAMO_MSG_INTERNAL_H
#define QUAMO_MSG_INTERNAL_H

#include <protobuf-c/protobuf-c.h>
#include <stddef.h>

/* Bytes one element of a repeated field of type t takes in its C array. */
static inline size_t msg_field_elem_size(ProtobufCType t)
{
    switch (t) {
    case PROTOBUF_C_TYPE_INT64:
    case PROTOBUF_C_TYPE_SINT64:
    case PROTOBUF_C_TYPE_SFIXED64:
    case PROTOBUF_C_TYPE_UINT64:
    case PROTOBUF_C_TYPE_FIXED64:
    case PROTOBUF_C_TYPE_DOUBLE: return 8;
    case PROTOBUF_C_TYPE_BOOL: return sizeof(protobuf_c_boolean);
    case PROTOBUF_C_TYPE_ENUM: return sizeof(int);
    case PROTOBUF_C_TYPE_STRING: return sizeof(char *);
    case PROTOBUF_C_TYPE_BYTES: return sizeof(ProtobufCBinaryData);
    case PROTOBUF_C_TYPE_MESSAGE: return sizeof(ProtobufCMessage *);
    default: return 4; /* int32, sint32, sfixed32, uint32, fixed32, float */
    }
}

#endif
