#!/usr/bin/env python3
"""Checks the served OpenAPI document and the exchanges an API test had
with the server against it.

    check_openapi.py DOC.json EXCHANGES.jsonl

DOC.json must pass openapi-spec-validator. Each line of EXCHANGES.jsonl is
one request and its answer: {"method", "path" (the route template, e.g.
/v1/jobs/{id}), "request" (JSON body or null), "status", "content_type",
"body" (JSON, or null when the answer is not JSON)}. Each must be an
operation of the document with its status (or "default") and media type;
a JSON answer must validate against its schema with every object closed
(a property the schema does not declare is an error), and the JSON body of
a request that succeeded against the operation's request schema (so a
field the server takes but the document lacks is found).

Then the check is shown to catch what it is for: a route, a request field,
a response field and an error code removed from the document must each
make it fail. Exit 1 on any finding."""
import copy
import json
import sys

from jsonschema import Draft202012Validator
from openapi_spec_validator import validate


def closed(schema):
    """`schema` with additionalProperties false on every object schema that
    lists properties and says nothing of others."""
    if isinstance(schema, dict):
        out = {k: closed(v) for k, v in schema.items()}
        if "properties" in out and "additionalProperties" not in out:
            out["additionalProperties"] = False
        return out
    if isinstance(schema, list):
        return [closed(v) for v in schema]
    return schema


def errors(doc, schema, value, close):
    components = closed(doc["components"]) if close else doc["components"]
    root = dict(closed(schema) if close else schema, components=components)
    return [e.message for e in Draft202012Validator(root).iter_errors(value)]


def media(content, content_type):
    """The documented media type that `content_type` is, or None."""
    base = (content_type or "").split(";")[0].strip()
    return base if base in (content or {}) else None


def check(doc, exchanges):
    found = []
    for n, ex in enumerate(exchanges):
        where = f"#{n} {ex['method'].upper()} {ex['path']} -> {ex['status']}"
        op = doc["paths"].get(ex["path"], {}).get(ex["method"])
        if op is None:
            # Not a route (404) or not its method (405): an error answer.
            if ex["status"] in (404, 405) and ex["body"] is not None:
                error = {"$ref": "#/components/schemas/Error"}
                found += [f"{where}: answer: {e}" for e in errors(doc, error, ex["body"], close=True)]
            else:
                found.append(f"{where}: no such operation in the document")
            continue
        responses = op["responses"]
        answer = responses.get(str(ex["status"])) or responses.get("default")
        if answer is None:
            found.append(f"{where}: status not documented")
            continue
        content = answer.get("content")
        if ex["status"] in (204, 304):
            if content:
                found.append(f"{where}: documented with a body")
        else:
            m = media(content, ex["content_type"])
            if m is None:
                found.append(f"{where}: content type {ex['content_type']!r} not documented "
                             f"(documented: {sorted(content or {})})")
            elif ex["body"] is not None:
                for e in errors(doc, content[m]["schema"], ex["body"], close=True):
                    found.append(f"{where}: answer: {e}")
        if ex.get("request") is not None and 200 <= ex["status"] < 300:
            schema = op.get("requestBody", {}).get("content", {}).get("application/json", {}).get("schema")
            if schema is None:
                found.append(f"{where}: a JSON request body that the document does not describe")
            else:
                for e in errors(doc, schema, ex["request"], close=False):
                    found.append(f"{where}: request: {e}")
    return found


def without(doc, path, *keys):
    """A copy of `doc` with the entry at `path` (a list of keys) removed, or
    with the values `keys` taken out of the list there."""
    doc = copy.deepcopy(doc)
    node = doc
    for k in path[:-1]:
        node = node[k]
    if keys:
        node[path[-1]] = [v for v in node[path[-1]] if v not in keys]
    else:
        del node[path[-1]]
    return doc


def main():
    doc = json.load(open(sys.argv[1]))
    exchanges = [json.loads(line) for line in open(sys.argv[2]) if line.strip()]
    validate(doc)
    found = check(doc, exchanges)
    for f in found:
        print(f, file=sys.stderr)
    if found:
        sys.exit(1)
    schemas = ["components", "schemas"]
    breaks = {
        "a route": ["paths", "/v1/jobs/{id}", "get"],
        "a request field": schemas + ["JobParams", "properties", "tip_contact"],
        "a response field": schemas + ["Job", "properties", "state"],
    }
    for what, path in breaks.items():
        if not check(without(doc, path), exchanges):
            print(f"the check does not notice {what} missing ({'/'.join(path)})", file=sys.stderr)
            sys.exit(1)
    code = schemas + ["ErrorCode", "enum"]
    if not check(without(doc, code, "not_found"), exchanges):
        print("the check does not notice an error code missing", file=sys.stderr)
        sys.exit(1)
    print(f"{len(exchanges)} exchanges match the document")


if __name__ == "__main__":
    main()
