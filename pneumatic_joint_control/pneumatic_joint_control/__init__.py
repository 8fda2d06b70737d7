"""1 kHz joint controller node: flatness pressure loop, PI position loop."""
