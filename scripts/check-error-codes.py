#!/usr/bin/env python3
"""Fails when the server can answer with an error code that the OpenAPI
document (src/http/openapi.json, schema Error, property code) does not list.

The codes are read from the source: the first string argument of the
ApiError constructors (and of the upload handler's `bad` shorthand), and the
status-to-code table of the guard (answers that came without a JSON body).
A code built any other way is not seen: keep to these forms."""
import glob
import json
import re
import sys

CALL = re.compile(
    r'(?:ApiError::(?:new|not_found|conflict|unprocessable|busy)|\bbad)\(\s*'
    r'(?:StatusCode::\w+,\s*)?"([a-z_]+)"'
)
TABLE = re.compile(r'StatusCode::\w+ => "([a-z_]+)"')

found = {}
for path in glob.glob("src/**/*.rs", recursive=True):
    text = open(path).read()
    for pattern in (CALL, TABLE):
        for m in pattern.finditer(text):
            found.setdefault(m.group(1), path)

doc = json.load(open("src/http/openapi.json"))
description = doc["components"]["schemas"]["Error"]["properties"]["code"]["description"]
listed = {c.strip() for c in description.split(":", 1)[1].split(",")}
missing = sorted(set(found) - listed)
for code in missing:
    print(f"{found[code]}: error code {code!r} is not listed in src/http/openapi.json (Error.code)")
if missing:
    sys.exit(1)
print(f"every error code of src/ is in the OpenAPI document ({len(found)} codes)")
