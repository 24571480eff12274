"""The book's machinery, apart from its methods: building and navigating the pages, the browser
check, manifests and the campaign runner, claims and tables, the layout rules, benchmark timing,
and the input checks (the one module the methods import)."""
