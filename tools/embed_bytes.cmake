# Turns a binary file into a C source defining quamo_descriptor_set[] and its size.
# Usage: cmake -DIN=file -DOUT=file.c -P embed_bytes.cmake
file(READ ${IN} hex HEX)
string(LENGTH "${hex}" n)
math(EXPR size "${n} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," body "${hex}")
string(REGEX REPLACE "(0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,)" "\\1\n" body "${body}")
file(WRITE ${OUT} "/* Generated from the FileDescriptorSet of proto/ (protoc-c --include_imports). */\n#include <stddef.h>\nconst unsigned char quamo_descriptor_set[] = {\n${body}\n};\nconst size_t quamo_descriptor_set_size = ${size};\n")
