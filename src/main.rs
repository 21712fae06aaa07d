fn main() {
    println!("uav-planner");
}
