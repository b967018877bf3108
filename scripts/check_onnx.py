"""Runs the official ONNX checker (full check, with shape inference) on each file."""
import sys

import onnx

for path in sys.argv[1:]:
    model = onnx.load(path)
    onnx.checker.check_model(model, full_check=True)
    print(f"onnx checker: {path}: ok (ir {model.ir_version}, opset {model.opset_import[0].version})")
