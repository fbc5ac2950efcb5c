# The default controller: the impulse stance law (controller/stance.py; the code's defaults, deviations
# from the authors' values in docs/deviations.md).
