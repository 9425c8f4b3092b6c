base: .
name: x
