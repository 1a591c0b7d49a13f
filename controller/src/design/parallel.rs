//! The initialisation's independent work (the gain table's Riccati solves, the
//! certificates' loops at each operating point) split over two threads where the machine
//! has a second core: the results are collected in their order, so they are those of the
//! sequential computation. Scoped threads: nothing outlives the call.

/// `f` over `items`, in order.
pub fn map<I: Sync, T: Send>(items: &[I], f: impl Fn(&I) -> T + Sync) -> Vec<T> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if cores < 2 || items.len() < 2 {
        return items.iter().map(&f).collect();
    }
    let (first, second) = items.split_at(items.len() / 2);
    std::thread::scope(|scope| {
        let other = std::thread::Builder::new().spawn_scoped(scope, || second.iter().map(&f).collect::<Vec<T>>());
        let mut out: Vec<T> = first.iter().map(&f).collect();
        match other {
            Ok(handle) => match handle.join() {
                Ok(rest) => out.extend(rest),
                Err(panic) => std::panic::resume_unwind(panic),
            },
            // No thread to be had: the second half here as well.
            Err(_) => out.extend(second.iter().map(&f)),
        }
        out
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_results_come_in_the_order_of_the_items() {
        for n in [0, 1, 2, 7, 111] {
            let items: Vec<usize> = (0..n).collect();
            assert_eq!(super::map(&items, |i| i * i), items.iter().map(|i| i * i).collect::<Vec<_>>());
        }
    }
}
