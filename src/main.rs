mod vtu;

fn main() {}
