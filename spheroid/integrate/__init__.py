"""Time integration: the stepper contract, the BDF-DAE and IDA steppers, the method names, the
accuracy presets, outcome detection, observers and progress bars."""
