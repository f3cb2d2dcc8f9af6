"""The experiment harness: episodes (demonstrate, learn, reproduce, judge every step on ground
truth), studies, reports, benchmarks and variants. The only part of ``sim`` that uses the
symbolic bridge."""
