from plancc.cli import main

raise SystemExit(main())
